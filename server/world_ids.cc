#include "server/world_ids.h"

#include <sys/random.h>

#include "pong/common/check.h"

namespace pong::server {
namespace {

constexpr uint64_t Rotl(uint64_t x, int b) { return (x << b) | (x >> (64 - b)); }

struct SipState {
  uint64_t v0, v1, v2, v3;
  void Round() {
    v0 += v1;
    v1 = Rotl(v1, 13);
    v1 ^= v0;
    v0 = Rotl(v0, 32);
    v2 += v3;
    v3 = Rotl(v3, 16);
    v3 ^= v2;
    v0 += v3;
    v3 = Rotl(v3, 21);
    v3 ^= v0;
    v2 += v1;
    v1 = Rotl(v1, 17);
    v1 ^= v2;
    v2 = Rotl(v2, 32);
  }
  void Compress(uint64_t m) {
    v3 ^= m;
    Round();
    Round();
    v0 ^= m;
  }
};

constexpr int kFeistelRounds = 4;

}  // namespace

uint64_t SipHash24(const std::array<uint64_t, 2>& key, uint64_t message) {
  SipState s{key[0] ^ 0x736f6d6570736575ull, key[1] ^ 0x646f72616e646f6dull,
             key[0] ^ 0x6c7967656e657261ull, key[1] ^ 0x7465646279746573ull};
  s.Compress(message);
  s.Compress(uint64_t{8} << 56);  // the final block: no bytes left, the length 8 on top
  s.v2 ^= 0xff;
  for (int i = 0; i < 4; ++i) s.Round();
  return s.v0 ^ s.v1 ^ s.v2 ^ s.v3;
}

WorldIds::WorldIds() {
  size_t got = 0;
  auto* bytes = reinterpret_cast<unsigned char*>(key_.data());
  while (got < sizeof(key_)) {
    const ssize_t n = getrandom(bytes + got, sizeof(key_) - got, 0);
    P2P_CHECK(n > 0);
    got += static_cast<size_t>(n);
  }
}

uint64_t WorldIds::Next() {
  while (true) {
    const uint64_t n = counter_++;
    auto left = static_cast<uint32_t>(n >> 32);
    auto right = static_cast<uint32_t>(n);
    for (uint64_t round = 0; round < kFeistelRounds; ++round) {
      const auto f = static_cast<uint32_t>(SipHash24(key_, (round << 32) | right));
      const uint32_t next = left ^ f;
      left = right;
      right = next;
    }
    const uint64_t id = (uint64_t{left} << 32) | right;
    if (id != 0) return id;  // the one counter that maps to 0 is skipped
  }
}

}  // namespace pong::server
