#pragma once

// What Linux's /proc says of a process on this machine: its resident memory and open
// descriptors, for the tools and tests that watch a server (pong-load's interval rows, the
// server's memory and connection tests).

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>

namespace p2p {

// The resident memory (VmRSS) of process `pid`, in bytes; nullopt when /proc does not say.
inline std::optional<uint64_t> ResidentBytes(int pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoull(line.substr(6)) * 1024;  // in kB
  }
  return std::nullopt;
}

// The open file descriptors of process `pid` (one per connection, among others); nullopt when
// /proc does not say.
inline std::optional<size_t> OpenFds(int pid) {
  std::error_code ec;
  const std::filesystem::directory_iterator fds("/proc/" + std::to_string(pid) + "/fd", ec);
  if (ec) return std::nullopt;
  return static_cast<size_t>(std::distance(begin(fds), end(fds)));
}

}  // namespace p2p
