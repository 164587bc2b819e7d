#pragma once

// What Linux's /proc says of a process on this machine: its resident memory, open descriptors
// and CPU time, for the tools and tests that watch a server (pong-load's interval rows, the
// server's memory, connection and CPU tests).

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <string>

#include <unistd.h>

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

// The CPU time process `pid` has used so far, user and system, in seconds (to the kernel's
// clock tick, 10 ms on most machines); nullopt when /proc does not say.
inline std::optional<double> CpuSeconds(int pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  // The command name (field 2) is in parentheses and may hold spaces: fields count after it.
  const size_t paren = text.rfind(')');
  if (paren == std::string::npos) return std::nullopt;
  std::istringstream fields(text.substr(paren + 1));
  std::string field;
  // Fields 3..13, then utime (14) and stime (15).
  for (int i = 3; i <= 13 && fields >> field; ++i) {
  }
  uint64_t utime = 0;
  uint64_t stime = 0;
  if (!(fields >> utime >> stime)) return std::nullopt;
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

}  // namespace p2p
