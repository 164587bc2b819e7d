#pragma once

// CHECK macros for broken invariants (bugs). They abort loudly with file, line and the failed
// condition; recoverable failures (bad config, bad input) use p2p::Status instead.

#include <cstdio>
#include <cstdlib>

#define P2P_CHECK(cond)                                                             \
  do {                                                                              \
    if (!(cond)) {                                                                  \
      std::fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                 \
    }                                                                               \
  } while (false)

#define P2P_CHECK_MSG(cond, msg)                                                              \
  do {                                                                                        \
    if (!(cond)) {                                                                            \
      std::fprintf(stderr, "%s:%d: CHECK failed: %s (%s)\n", __FILE__, __LINE__, #cond, msg); \
      std::abort();                                                                           \
    }                                                                                         \
  } while (false)
