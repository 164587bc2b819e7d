#pragma once

// Crash-safe file output for experiment results: a file is either absent or complete, never
// torn, even when the process is killed (SIGKILL, power loss) in the middle of a write.

#include <filesystem>
#include <string>
#include <string_view>

#include "pong/common/status.h"

namespace bootstrap::analysis {

// Writes `content` to `path` atomically: to `path`.tmp first, fsync, rename over `path`, then
// fsync the directory. kUnavailable naming the path and the OS error on failure.
p2p::Status WriteFileAtomically(const std::filesystem::path& path, std::string_view content);

// The whole content of `path`; kNotFound when it does not exist, kUnavailable on a read error.
p2p::Result<std::string> ReadFile(const std::filesystem::path& path);

}  // namespace bootstrap::analysis
