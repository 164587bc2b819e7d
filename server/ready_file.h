#pragma once

// The ready file of a server process (pong-server --ready-file, pong-bench-echo): JSON naming
// where it listens, written once it does, for whoever started it and polls for the file.

#include <string>

namespace pong::server {

// Writes `text` to `path` whole: to `path`.tmp, renamed over `path`, so a reader polling for
// `path` never sees half of it. False when the file cannot be written.
bool WriteReadyFile(const std::string& path, const std::string& text);

}  // namespace pong::server
