#pragma once

#include <string>

namespace intrinsic {

// How a solve ended, as every solver summary reports it (the role of Ceres' TerminationType).
enum class TerminationType {
  kConvergence,    // its stopping rule was met: a tolerance, or the fixed schedule it runs
  kNoConvergence,  // an iteration limit stopped it first: the result is the last iterate, usable
  kFailure,        // no usable result (non-finite values): the message says why
};
std::string to_string(TerminationType type);  // "convergence", "no convergence", "failure"

struct Termination {
  TerminationType type = TerminationType::kConvergence;
  std::string message;  // empty on convergence; else what stopped short, naming where

  bool usable() const { return type != TerminationType::kFailure; }
  // The worse of the two ends (failure, then no convergence, then convergence); the messages of
  // ends that are not convergence are joined with "; ".
  void merge(const Termination& other);
};

}  // namespace intrinsic
