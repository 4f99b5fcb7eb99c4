#include "intrinsic/core/termination.hpp"

#include <gtest/gtest.h>

namespace intrinsic {
namespace {

TEST(Termination, MergeKeepsTheWorseEndAndEveryMessage) {
  Termination end;
  EXPECT_TRUE(end.usable());
  end.merge({});
  EXPECT_EQ(end.type, TerminationType::kConvergence);
  EXPECT_EQ(end.message, "");

  end.merge({TerminationType::kNoConvergence, "a: limit"});
  EXPECT_EQ(end.type, TerminationType::kNoConvergence);
  EXPECT_TRUE(end.usable());
  end.merge({TerminationType::kFailure, "b: not finite"});
  end.merge({TerminationType::kNoConvergence, "c: limit"});
  EXPECT_EQ(end.type, TerminationType::kFailure);  // not lowered by a later, milder end
  EXPECT_FALSE(end.usable());
  EXPECT_EQ(end.message, "a: limit; b: not finite; c: limit");
}

TEST(Termination, NamesEachType) {
  EXPECT_EQ(to_string(TerminationType::kConvergence), "convergence");
  EXPECT_EQ(to_string(TerminationType::kNoConvergence), "no convergence");
  EXPECT_EQ(to_string(TerminationType::kFailure), "failure");
}

}  // namespace
}  // namespace intrinsic
