#pragma once

// Registry: a process's metrics (counters, gauges, histograms) and their rendering in
// Prometheus' text exposition format, version 0.0.4. Updating a metric is a relaxed atomic
// operation, never a lock, so the code it measures does not wait on a scrape; registering
// and rendering take the registry's mutex. Metrics live as long as the registry and are
// registered once, at start-up: a name registered twice with the same labels is a bug
// (CHECK). Names follow Prometheus' rules (docs/METRICS.md): [a-zA-Z_:][a-zA-Z0-9_:]*, base
// units, counters ending in _total.

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/mutex.h"

namespace pong::metrics {

using Labels = std::vector<std::pair<std::string, std::string>>;

class Counter {
 public:
  void Increment(double by = 1) { value_.fetch_add(by, std::memory_order_relaxed); }
  double value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<double> value_{0};
};

class Gauge {
 public:
  void Set(double v) { value_.store(v, std::memory_order_relaxed); }
  void Add(double by) { value_.fetch_add(by, std::memory_order_relaxed); }
  double value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<double> value_{0};
};

// Observations counted into buckets of upper bounds `bounds` (ascending) and +Inf.
class Histogram {
 public:
  explicit Histogram(std::vector<double> bounds);
  void Observe(double value);

  const std::vector<double>& bounds() const { return bounds_; }
  // Cumulative counts per bound, then +Inf (= count()).
  std::vector<uint64_t> CumulativeCounts() const;
  double sum() const { return sum_.load(std::memory_order_relaxed); }
  uint64_t count() const { return count_.load(std::memory_order_relaxed); }

 private:
  std::vector<double> bounds_;
  std::unique_ptr<std::atomic<uint64_t>[]> buckets_;  // bounds_.size() + 1, not cumulative
  std::atomic<double> sum_{0};
  std::atomic<uint64_t> count_{0};
};

// A histogram's state at a scrape: cumulative counts per bound, then +Inf (= the count), and
// the sum of the observations.
struct HistogramValue {
  std::vector<uint64_t> cumulative;
  double sum = 0;
};

// Exponential bucket bounds: start, start * factor, ... (count of them).
std::vector<double> ExponentialBuckets(double start, double factor, int count);

class Registry {
 public:
  Registry() = default;
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  // The returned references stay valid as long as the registry.
  Counter& AddCounter(const std::string& name, const std::string& help, const Labels& labels = {});
  Gauge& AddGauge(const std::string& name, const std::string& help, const Labels& labels = {});
  Histogram& AddHistogram(const std::string& name, const std::string& help,
                          std::vector<double> bounds, const Labels& labels = {});
  // Metrics whose value `read` computes at each scrape (read must be thread-safe).
  void AddCounterFunction(const std::string& name, const std::string& help,
                          std::function<double()> read, const Labels& labels = {});
  void AddGaugeFunction(const std::string& name, const std::string& help,
                        std::function<double()> read, const Labels& labels = {});
  // A histogram of upper bounds `bounds` whose state `read` computes at each scrape (it must be
  // thread-safe and return bounds.size() + 1 cumulative counts).
  void AddHistogramFunction(const std::string& name, const std::string& help,
                            std::vector<double> bounds, std::function<HistogramValue()> read,
                            const Labels& labels = {});

  // Every metric in the text format 0.0.4, families in registration order.
  std::string Render() const;

 private:
  enum class Type { kCounter, kGauge, kHistogram };
  struct Series {
    Labels labels;
    std::function<double()> read;  // counters and gauges
    std::vector<double> bounds;    // histograms
    std::function<HistogramValue()> read_histogram;
  };
  struct Family {
    std::string name;
    std::string help;
    Type type;
    std::vector<Series> series;
  };
  void Add(const std::string& name, const std::string& help, Type type, Series series)
      REQUIRES(mu_);

  mutable p2p::Mutex mu_;
  std::vector<Family> families_ GUARDED_BY(mu_);
  std::deque<Counter> counters_ GUARDED_BY(mu_);
  std::deque<Gauge> gauges_ GUARDED_BY(mu_);
  std::deque<Histogram> histograms_ GUARDED_BY(mu_);
};

// The text format's escaping: of a label value (backslash, double quote, line feed) and of a
// HELP text (backslash, line feed).
std::string EscapeLabelValue(const std::string& value);
std::string EscapeHelp(const std::string& help);
// A sample value as the format writes it: +Inf, -Inf, NaN or the shortest exact decimal.
std::string FormatValue(double value);

}  // namespace pong::metrics
