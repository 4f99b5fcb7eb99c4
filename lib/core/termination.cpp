#include "intrinsic/core/termination.hpp"

namespace intrinsic {

std::string to_string(TerminationType type) {
  switch (type) {
    case TerminationType::kConvergence: return "convergence";
    case TerminationType::kNoConvergence: return "no convergence";
    case TerminationType::kFailure: return "failure";
  }
  return "unknown";
}

void Termination::merge(const Termination& other) {
  if (other.type == TerminationType::kConvergence) return;
  if (other.type > type) type = other.type;
  message = message.empty() ? other.message : message + "; " + other.message;
}

}  // namespace intrinsic
