#pragma once

// Deterministic random numbers, identical on every machine and standard library.
//
// The standard distributions are implementation-defined, so the few we need are written here
// over a fixed engine (xoshiro256**, seeded by SplitMix64). Every stochastic component owns
// its Rng; seeds are derived from one root seed with DeriveSeed(root, tag, index), never from
// time or std::random_device.

#include <array>
#include <bit>
#include <cstdint>
#include <string_view>

#include "pong/common/check.h"

namespace p2p {

__extension__ using Uint128 = unsigned __int128;

// One step of SplitMix64: advances `state` and returns a well-mixed 64-bit value.
constexpr uint64_t SplitMix64(uint64_t& state) {
  state += 0x9e3779b97f4a7c15ULL;
  uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// 64-bit FNV-1a of a stream tag, so seeds can be derived from readable names.
constexpr uint64_t HashTag(std::string_view tag) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : tag) {
    h ^= static_cast<uint8_t>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

// The documented seed derivation: the seed of stream `tag` number `index` under `root`.
// DeriveSeed(root, "world", k) and DeriveSeed(root, "agent", k) are independent streams.
constexpr uint64_t DeriveSeed(uint64_t root, std::string_view tag, uint64_t index = 0) {
  uint64_t s = root ^ HashTag(tag);
  SplitMix64(s);
  s ^= index * 0xd1b54a32d192ed03ULL;
  return SplitMix64(s);
}

// xoshiro256** generator. Copyable value type: copying an Rng forks its stream exactly.
class Rng {
 public:
  explicit constexpr Rng(uint64_t seed = 0) {
    uint64_t s = seed;
    for (auto& word : state_) word = SplitMix64(s);
  }

  // Next raw 64-bit value.
  constexpr uint64_t Next() {
    const uint64_t result = std::rotl(state_[1] * 5, 7) * 9;
    const uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = std::rotl(state_[3], 45);
    return result;
  }

  // Uniform double in [0, 1), 53 random bits.
  constexpr double Uniform01() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

  // Uniform double in [lo, hi).
  constexpr double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform01(); }

  // Uniform integer in [0, n), n > 0, without modulo bias (Lemire's method).
  constexpr uint64_t UniformInt(uint64_t n) {
    P2P_CHECK(n > 0);
    Uint128 m = static_cast<Uint128>(Next()) * n;
    auto low = static_cast<uint64_t>(m);
    if (low < n) {
      const uint64_t threshold = (0 - n) % n;
      while (low < threshold) {
        m = static_cast<Uint128>(Next()) * n;
        low = static_cast<uint64_t>(m);
      }
    }
    return static_cast<uint64_t>(m >> 64);
  }

  // True with probability p.
  constexpr bool Bernoulli(double p) { return Uniform01() < p; }

  friend constexpr bool operator==(const Rng&, const Rng&) = default;

 private:
  std::array<uint64_t, 4> state_{};
};

}  // namespace p2p
