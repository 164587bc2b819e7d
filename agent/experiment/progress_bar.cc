#include "agent/experiment/progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace bootstrap::experiment {
namespace {

std::string Duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto s = static_cast<int64_t>(std::llround(seconds));
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, s % 3600 / 60);
  if (s >= 60) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

std::string Rate(double per_second) {
  if (per_second >= 1e6) return fmt::format("{:.2f}M", per_second / 1e6);
  if (per_second >= 1e3) return fmt::format("{:.1f}k", per_second / 1e3);
  return fmt::format("{:.0f}", per_second);
}

// The bar on a stream, if any: the newest one constructed and not yet finished. A process
// draws one bar at a time, on stderr.
struct ActiveBar {
  p2p::Mutex mutex;
  ProgressBar* bar GUARDED_BY(mutex) = nullptr;
};
ActiveBar& Active() {
  static ActiveBar active;
  return active;
}

}  // namespace

ProgressBar::ProgressBar(int total, int already_done, std::FILE* out)
    : total_(total),
      already_done_(already_done),
      out_(out),
      tty_(out != nullptr && ::isatty(::fileno(out)) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {
  if (out_ == nullptr) return;
  ActiveBar& active = Active();
  const p2p::MutexLock lock(active.mutex);
  active.bar = this;
}

ProgressBar::~ProgressBar() { LeaveStream(); }

void ProgressBar::LeaveStream() {
  ActiveBar& active = Active();
  const p2p::MutexLock lock(active.mutex);
  if (active.bar == this) active.bar = nullptr;
}

void ProgressBar::AddSteps(int64_t steps) {
  const p2p::MutexLock lock(mu_);
  steps_ += steps;
  MaybeDraw(false);
}

void ProgressBar::TrialDone() {
  const p2p::MutexLock lock(mu_);
  ++done_;
  MaybeDraw(false);
}

void ProgressBar::Finish() {
  LeaveStream();
  const p2p::MutexLock lock(mu_);
  MaybeDraw(true);
  finished_ = true;
  if (out_ != nullptr && tty_) std::fputc('\n', out_);
}

void ProgressBar::Print(const std::string& line) {
  const p2p::MutexLock lock(mu_);
  if (out_ == nullptr) return;
  const bool drawn = tty_ && !finished_;
  std::fprintf(out_, drawn ? "\r%s\033[K\n" : "%s\n", line.c_str());
  if (drawn) MaybeDraw(true);
  std::fflush(out_);
}

void PrintLine(std::FILE* out, const std::string& line) {
  ActiveBar& active = Active();
  const p2p::MutexLock lock(active.mutex);
  ProgressBar* bar = active.bar;
  if (bar != nullptr && bar->out_ == out) {
    bar->Print(line);
    return;
  }
  std::fprintf(out, "%s\n", line.c_str());
  std::fflush(out);
}

int64_t ProgressBar::steps() const {
  const p2p::MutexLock lock(mu_);
  return steps_;
}

double ProgressBar::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::string ProgressBar::FormatLine(int done, int total, int done_this_run, int64_t steps,
                                    double elapsed_seconds) {
  constexpr int kWidth = 20;
  const int filled = total > 0 ? std::clamp(done * kWidth / total, 0, kWidth) : kWidth;
  const double rate = elapsed_seconds > 0 ? static_cast<double>(steps) / elapsed_seconds : 0;
  const double left = done_this_run > 0 ? elapsed_seconds / done_this_run * (total - done)
                                        : std::numeric_limits<double>::quiet_NaN();
  return fmt::format("[{}{}] {:>{}}/{} trials  {} steps/s  elapsed {}  left {}",
                     std::string(static_cast<size_t>(filled), '#'),
                     std::string(static_cast<size_t>(kWidth - filled), '-'), done,
                     std::to_string(total).size(), total, Rate(rate), Duration(elapsed_seconds),
                     done >= total ? "0s" : Duration(left));
}

void ProgressBar::MaybeDraw(bool force) {
  if (out_ == nullptr || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  const auto interval = tty_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(10000);
  if (!force && now - last_draw_ < interval) return;
  last_draw_ = now;
  const std::string line = FormatLine(already_done_ + done_, total_, done_, steps_,
                                      std::chrono::duration<double>(now - start_).count());
  std::fprintf(out_, tty_ ? "\r%s\033[K" : "%s\n", line.c_str());
  std::fflush(out_);
}

}  // namespace bootstrap::experiment
