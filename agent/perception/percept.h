#pragma once

// Percepts: the properties the agent's perceptual functions extract from a connected component
// of active pixels (paper section II.A): centroid x and y, area and perimeter. PerceptSet is a
// small bit set of them, used for a tracker's static set S and dynamic set D.

#include <array>
#include <cstdint>
#include <string_view>

namespace bootstrap::perception {

// One percept. The order is the canonical order of percepts within an object (x before y).
enum class Percept : uint8_t { kX = 0, kY = 1, kArea = 2, kPerimeter = 3 };
inline constexpr int kNumPercepts = 4;
inline constexpr std::array<Percept, kNumPercepts> kAllPercepts = {
    Percept::kX, Percept::kY, Percept::kArea, Percept::kPerimeter};

// The percept's short name as used in variable names: "x", "y", "area", "perimeter".
constexpr std::string_view PerceptName(Percept p) {
  constexpr std::array<std::string_view, kNumPercepts> kNames = {"x", "y", "area", "perimeter"};
  return kNames[static_cast<size_t>(p)];
}

// The values of all percepts of one observation, indexed by Percept.
using PerceptValues = std::array<double, kNumPercepts>;

// A set of percepts (value type, 4 bits). The empty set is PerceptSet{}; All() is P.
class PerceptSet {
 public:
  constexpr PerceptSet() = default;
  static constexpr PerceptSet All() { return PerceptSet((1u << kNumPercepts) - 1); }
  static constexpr PerceptSet Of(Percept p) { return PerceptSet(Bit(p)); }

  constexpr bool Contains(Percept p) const { return (bits_ & Bit(p)) != 0; }
  constexpr void Insert(Percept p) { bits_ = static_cast<uint8_t>(bits_ | Bit(p)); }
  constexpr bool empty() const { return bits_ == 0; }
  constexpr int size() const { return __builtin_popcount(bits_); }

  // Set algebra: union, intersection and complement within P.
  constexpr PerceptSet operator|(PerceptSet o) const { return PerceptSet(bits_ | o.bits_); }
  constexpr PerceptSet operator&(PerceptSet o) const { return PerceptSet(bits_ & o.bits_); }
  constexpr PerceptSet Complement() const { return PerceptSet(~bits_ & All().bits_); }

  friend constexpr bool operator==(PerceptSet, PerceptSet) = default;

 private:
  constexpr explicit PerceptSet(unsigned bits) : bits_(static_cast<uint8_t>(bits)) {}
  static constexpr unsigned Bit(Percept p) { return 1u << static_cast<unsigned>(p); }
  uint8_t bits_ = 0;
};

}  // namespace bootstrap::perception
