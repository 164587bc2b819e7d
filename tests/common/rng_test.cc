// The random streams every experiment is built on, pinned: the first values of SplitMix64,
// the tag hash, the seed derivation and each Rng draw for fixed seeds. A change to any of them
// would silently change every world, every trial and every published figure; here it fails.
// The expected values were computed by an independent implementation of the published
// algorithms (SplitMix64, FNV-1a, xoshiro256**, Lemire's bounded integers) and agree with
// their reference outputs where those exist (SplitMix64 from 0, FNV-1a of "" and "a").
#include "pong/common/rng.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <set>
#include <vector>

namespace p2p {
namespace {

// The first n raw values of an Rng seeded with `seed`.
std::vector<uint64_t> FirstValues(uint64_t seed, int n) {
  Rng rng(seed);
  std::vector<uint64_t> values;
  values.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) values.push_back(rng.Next());
  return values;
}

TEST(SplitMix64, MatchesTheReferenceSequenceFromZero) {
  uint64_t state = 0;
  EXPECT_EQ(SplitMix64(state), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(SplitMix64(state), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(SplitMix64(state), 0x06c45d188009454fULL);
  EXPECT_EQ(SplitMix64(state), 0xf88bb8a8724c81ecULL);
  EXPECT_EQ(state, 4 * 0x9e3779b97f4a7c15ULL);  // the state advances by the golden gamma
}

TEST(HashTag, IsFnv1aOfTheTagBytes) {
  EXPECT_EQ(HashTag(""), 0xcbf29ce484222325ULL);  // the FNV-1a offset basis
  EXPECT_EQ(HashTag("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(HashTag("world"), 0x4f59ff5e730c8af3ULL);
}

TEST(DeriveSeed, PinnedForFixedRootsTagsAndIndices) {
  EXPECT_EQ(DeriveSeed(0, "world"), 0x827725dbb60673f9ULL);
  EXPECT_EQ(DeriveSeed(0, "agent"), 0x95e506cfff0c83abULL);
  EXPECT_EQ(DeriveSeed(42, "world", 0), 0xf3421e403cf7158cULL);
  EXPECT_EQ(DeriveSeed(42, "world", 1), 0x87e5634fcfaaed81ULL);
  EXPECT_EQ(DeriveSeed(42, "agent", 3), 0x3c129f999b34a129ULL);
}

// The experiments' seeds under their default root seed 1 (docs/experiments.md): trial k's
// world and agent, and the agent's perception, policy and evaluation streams (agent/runtime).
TEST(DeriveSeed, PinnedForTheExperimentsDefaultSeeds) {
  const std::array<uint64_t, 3> world = {0x7e452b7c3a958542ULL, 0x1edb3caf97f46515ULL,
                                         0xdca1d0e30bc2d2bdULL};
  const std::array<uint64_t, 3> agent = {0x720a1ae216ccdf50ULL, 0xff425be041a04461ULL,
                                         0xec64b54822d5a0aeULL};
  for (uint64_t k = 0; k < 3; ++k) {
    EXPECT_EQ(DeriveSeed(1, "world", k), world[k]) << "trial " << k;
    EXPECT_EQ(DeriveSeed(1, "agent", k), agent[k]) << "trial " << k;
  }
  EXPECT_EQ(DeriveSeed(agent[0], "perception"), 0x9743821ce469d45aULL);
  EXPECT_EQ(DeriveSeed(agent[0], "policy"), 0xcd05eccebdfddffdULL);
  EXPECT_EQ(DeriveSeed(agent[0], "evaluation"), 0x8eaf62c5c678c6a5ULL);
}

TEST(DeriveSeed, IndexZeroIsTheDefaultAndStreamsDiffer) {
  EXPECT_EQ(DeriveSeed(7, "world"), DeriveSeed(7, "world", 0));
  // 4 roots x 3 tags x 64 indices: no two streams share a seed.
  std::set<uint64_t> seeds;
  for (uint64_t root : {0ULL, 1ULL, 2ULL, 0xffffffffffffffffULL}) {
    for (const char* tag : {"world", "agent", "policy"}) {
      for (uint64_t index = 0; index < 64; ++index) seeds.insert(DeriveSeed(root, tag, index));
    }
  }
  EXPECT_EQ(seeds.size(), 4u * 3u * 64u);
}

TEST(DeriveSeed, IsAConstantExpression) {
  static_assert(DeriveSeed(42, "agent", 3) == 0x3c129f999b34a129ULL);
  static_assert(HashTag("a") == 0xaf63dc4c8601ec8cULL);
}

TEST(Rng, NextIsPinnedForFixedSeeds) {
  EXPECT_EQ(FirstValues(0, 4),
            (std::vector<uint64_t>{0x99ec5f36cb75f2b4ULL, 0xbf6e1f784956452aULL,
                                   0x1a5f849d4933e6e0ULL, 0x6aa594f1262d2d2cULL}));
  EXPECT_EQ(FirstValues(1, 4),
            (std::vector<uint64_t>{0xb3f2af6d0fc710c5ULL, 0x853b559647364ceaULL,
                                   0x92f89756082a4514ULL, 0x642e1c7bc266a3a7ULL}));
  EXPECT_EQ(FirstValues(42, 4),
            (std::vector<uint64_t>{0x15780b2e0c2ec716ULL, 0x6104d9866d113a7eULL,
                                   0xae17533239e499a1ULL, 0xecb8ad4703b360a1ULL}));
  // The world of the default experiment's trial 0.
  EXPECT_EQ(FirstValues(0x7e452b7c3a958542ULL, 2),
            (std::vector<uint64_t>{0x7334e86c97fbc7f4ULL, 0xedee266e76391ef8ULL}));
}

TEST(Rng, DefaultSeedIsZero) { EXPECT_EQ(Rng(), Rng(0)); }

TEST(Rng, Uniform01IsPinnedAndUsesTheTop53Bits) {
  Rng rng(42);
  // Exact: a 53-bit integer times 2^-53 is representable.
  EXPECT_EQ(rng.Uniform01(), 0.08386297105988216);
  EXPECT_EQ(rng.Uniform01(), 0.3789802506626686);
  EXPECT_EQ(rng.Uniform01(), 0.6800434110281394);
  Rng raw(42);
  EXPECT_EQ(Rng(42).Uniform01(), static_cast<double>(raw.Next() >> 11) / 9007199254740992.0);
}

TEST(Rng, UniformIsPinnedAndInItsHalfOpenRange) {
  Rng rng(7);
  EXPECT_DOUBLE_EQ(rng.Uniform(-1.0, 2.0), 1.1017294465390686);
  EXPECT_DOUBLE_EQ(rng.Uniform(-1.0, 2.0), -0.16374631157864716);
  EXPECT_DOUBLE_EQ(rng.Uniform(-1.0, 2.0), 1.5188823856292593);
  for (int i = 0; i < 10000; ++i) {
    const double u = rng.Uniform(-1.0, 2.0);
    ASSERT_GE(u, -1.0);
    ASSERT_LT(u, 2.0);
  }
}

TEST(Rng, UniformIntIsPinned) {
  Rng dice(42);
  std::vector<uint64_t> rolls;
  rolls.reserve(10);
  for (int i = 0; i < 10; ++i) rolls.push_back(dice.UniformInt(6));
  EXPECT_EQ(rolls, (std::vector<uint64_t>{0, 2, 4, 5, 5, 4, 4, 5, 4, 3}));

  Rng large(3);
  EXPECT_EQ(large.UniformInt(1000000000), 690638295u);
  EXPECT_EQ(large.UniformInt(1000000000), 640581006u);
  EXPECT_EQ(large.UniformInt(1000000000), 218262373u);
  EXPECT_EQ(large.UniformInt(1000000000), 533961626u);
}

// n = 2^63 + 1 rejects almost half of the raw values: the pinned values pass through the
// rejection loop.
TEST(Rng, UniformIntRejectionPathIsPinned) {
  Rng rng(3);
  const uint64_t n = (1ULL << 63) + 1;
  EXPECT_EQ(rng.UniformInt(n), 6370013938770462304ULL);
  EXPECT_EQ(rng.UniformInt(n), 5908316944864129655ULL);
  EXPECT_EQ(rng.UniformInt(n), 2013115070431952552ULL);
  EXPECT_EQ(rng.UniformInt(n), 4924926734617779701ULL);
}

TEST(Rng, UniformIntCoversItsRangeEvenly) {
  Rng rng(11);
  std::array<int, 6> counts{};
  const int draws = 60000;
  for (int i = 0; i < draws; ++i) {
    const uint64_t v = rng.UniformInt(6);
    ASSERT_LT(v, 6u);
    ++counts[v];
  }
  // Fixed seed, so not flaky: each face within 3% of its expected 10,000.
  for (int count : counts) EXPECT_NEAR(count, draws / 6.0, draws / 6.0 * 0.03);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(rng.UniformInt(1), 0u);
}

TEST(Rng, BernoulliIsPinnedAndExactAtItsEnds) {
  Rng rng(7);
  std::vector<bool> coins;
  coins.reserve(8);
  for (int i = 0; i < 8; ++i) coins.push_back(rng.Bernoulli(0.25));
  EXPECT_EQ(coins, (std::vector<bool>{false, false, false, false, false, false, true, true}));
  for (int i = 0; i < 1000; ++i) {
    EXPECT_FALSE(rng.Bernoulli(0.0));
    EXPECT_TRUE(rng.Bernoulli(1.0));
  }
}

TEST(Rng, ACopyForksTheStreamExactly) {
  Rng a(5);
  a.Next();
  Rng b = a;
  EXPECT_EQ(a, b);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.Next(), b.Next());
  b.Next();
  EXPECT_NE(a, b);
}

TEST(Rng, SameSeedSameStreamDifferentSeedDifferentStream) {
  EXPECT_EQ(FirstValues(123, 50), FirstValues(123, 50));
  EXPECT_NE(FirstValues(123, 1), FirstValues(124, 1));
}

TEST(RngDeathTest, UniformIntOfZeroIsABug) {
  Rng rng(1);
  EXPECT_DEATH(rng.UniformInt(0), "CHECK failed: n > 0");
}

}  // namespace
}  // namespace p2p
