#pragma once

// The access token of a pong-web that listens beyond loopback (--token-file; docs/WEB.md,
// "Safety"): read from a file so that it never shows in a process list.

#include <string>

#include "pong/common/status.h"

namespace pong::web {

// Fewest characters a token may have.
inline constexpr size_t kMinTokenChars = 16;

// The token in `path`: its text without surrounding whitespace, at least kMinTokenChars of
// A-Z a-z 0-9 . _ ~ - (they go into a cookie and a URL unescaped). kInvalidArgument naming the
// file and the fault: unreadable, too short, another character.
p2p::Result<std::string> ReadAccessToken(const std::string& path);

}  // namespace pong::web
