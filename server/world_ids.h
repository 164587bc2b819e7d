#pragma once

// WorldIds: the ids CreateWorld hands out. They cannot be guessed from the ids a client has
// seen, are never 0 and never repeat while the server runs: id n is a keyed pseudo-random
// permutation of the 64-bit counter n (a 4-round Feistel network over two 32-bit halves
// whose round function is SipHash-2-4), keyed at construction from the operating system's
// CSPRNG (getrandom). A permutation cannot repeat, and its key is not derivable from outputs.
// Ids take no part in any world's simulation, so runs stay identical whatever ids they get.

#include <array>
#include <cstdint>

namespace pong::server {

class WorldIds {
 public:
  // Keys the permutation from getrandom(2); CHECK-fails if the kernel gives no randomness.
  WorldIds();
  // The next id: non-zero and distinct from every id returned before.
  uint64_t Next();

 private:
  std::array<uint64_t, 2> key_;
  uint64_t counter_ = 0;
};

// SipHash-2-4 of the 8-byte little-endian message `message` under the 128-bit key
// (key[0], key[1]), as in Aumasson and Bernstein's reference. Exposed for its test.
uint64_t SipHash24(const std::array<uint64_t, 2>& key, uint64_t message);

}  // namespace pong::server
