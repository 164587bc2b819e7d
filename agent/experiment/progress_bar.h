#pragma once

// ProgressBar: a one-line progress report of a long experiment on a stream (stderr):
//   [##########----------]  412/800 trials  61.2k steps/s  elapsed 2m05s  left 1m58s
// Redrawn in place (carriage return) at most 5 times a second on a terminal; on a pipe or
// file, one line every 10 seconds and at the end. Thread-safe: workers report steps and
// finished trials concurrently. The clock only decides what is printed, never a result.
//
// While a bar is on a stream (from its construction to Finish), PrintLine puts a line from
// anywhere in the process (a "waiting for a server" line of a worker's connection, say) above
// it, so that no line breaks into the bar.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include "common/mutex.h"

namespace bootstrap::experiment {

class ProgressBar {
 public:
  // `total` trials of which `already_done` finished in an earlier run (not timed). `out` is
  // borrowed; nullptr disables output.
  ProgressBar(int total, int already_done, std::FILE* out);
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  ~ProgressBar();

  // Steps taken by a running trial (counted into steps per second).
  void AddSteps(int64_t steps) EXCLUDES(mu_);
  // One trial finished.
  void TrialDone() EXCLUDES(mu_);
  // Prints the final line (and a newline on a terminal); the bar is off its stream after it.
  void Finish() EXCLUDES(mu_);
  // Prints `line` (a message, no newline) on a line of its own: on a terminal the bar is
  // cleared first and redrawn below it, until Finish.
  void Print(const std::string& line) EXCLUDES(mu_);

  int64_t steps() const EXCLUDES(mu_);
  double elapsed_seconds() const;

  // The line for the given counts (no carriage return or newline), for tests.
  static std::string FormatLine(int done, int total, int done_this_run, int64_t steps,
                                double elapsed_seconds);

 private:
  void MaybeDraw(bool force) REQUIRES(mu_);
  void LeaveStream();  // PrintLine no longer goes through this bar
  friend void PrintLine(std::FILE* out, const std::string& line);

  const int total_;
  const int already_done_;
  std::FILE* const out_;
  const bool tty_;
  const std::chrono::steady_clock::time_point start_;
  mutable p2p::Mutex mu_;
  int done_ GUARDED_BY(mu_) = 0;  // this run
  int64_t steps_ GUARDED_BY(mu_) = 0;
  bool finished_ GUARDED_BY(mu_) = false;
  std::chrono::steady_clock::time_point last_draw_ GUARDED_BY(mu_);
};

// Prints `line` (no newline) on a line of its own on `out`: through the ProgressBar on `out`
// when one is there (ProgressBar::Print), else directly. Thread-safe; one whole line per call.
void PrintLine(std::FILE* out, const std::string& line);

}  // namespace bootstrap::experiment
