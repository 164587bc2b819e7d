#include "agent/learning/qualitative.h"

#include <cmath>

#include "pong/common/check.h"

namespace bootstrap::learning {

p2p::Status QualitativeConfig::Validate() const {
  if (!(tolerance >= 0) || !std::isfinite(tolerance)) {
    return p2p::InvalidArgument("qualitative tolerance must be finite and >= 0");
  }
  return p2p::Status::Ok();
}

Qual Qualify(double value, double tolerance) {
  P2P_CHECK(!std::isnan(value));
  if (value < -tolerance) return Qual::kNeg;
  if (value > tolerance) return Qual::kPos;
  return Qual::kZero;
}

std::string_view QualName(Qual q) {
  switch (q) {
    case Qual::kNeg:
      return "[-]";
    case Qual::kZero:
      return "[0]";
    case Qual::kPos:
      return "[+]";
  }
  return "[?]";
}

}  // namespace bootstrap::learning
