#pragma once

// Qualitative abstraction (paper section II.C): a derived variable's value becomes one of
// three qualitative values around its natural landmark 0 - steady state for a derivative,
// equality for a difference.

#include <cstdint>
#include <string_view>

#include "pong/common/status.h"

namespace bootstrap::learning {

// [-], [0], [+]. The underlying values 0, 1, 2 are the feature offsets within a variable.
enum class Qual : uint8_t { kNeg = 0, kZero = 1, kPos = 2 };
inline constexpr int kNumQuals = 3;

struct QualitativeConfig {
  // Half-width of the landmark, pixels (or pixels per step for derivatives), >= 0.
  // |v| <= tolerance is [0]. The default, a quarter pixel: the centroids of unoccluded
  // objects sit on half-pixel positions, so their differences and per-step changes are
  // multiples of 1/2 px; a quarter pixel separates exact equality from the smallest such
  // step and absorbs floating-point rounding. It is deliberately below one pixel so that [0]
  // means "equal" (the landmark), not "close".
  double tolerance = 0.25;

  p2p::Status Validate() const;
};

// [-] when value < -tolerance, [+] when value > tolerance, [0] otherwise (|value| <=
// tolerance). `value` must not be NaN (a NaN variable has no qualitative value; CHECKed).
Qual Qualify(double value, double tolerance);

// "[-]", "[0]" or "[+]".
std::string_view QualName(Qual q);

}  // namespace bootstrap::learning
