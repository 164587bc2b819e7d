#pragma once

// CPU time (user + system) of a process, for pong-bench's CPU per world-step: this process's
// from getrusage (microsecond resolution), another one's from /proc/PID/stat (the kernel's
// clock ticks, 10 ms on Linux: a row should run for a second or more to resolve it).

#include <sys/types.h>

#include <optional>

namespace pong::bench {

// CPU seconds of every thread of this process so far.
double SelfCpuSeconds();

// CPU seconds of process `pid` so far; nullopt when it cannot be read (the process is gone).
std::optional<double> ProcessCpuSeconds(pid_t pid);

}  // namespace pong::bench
