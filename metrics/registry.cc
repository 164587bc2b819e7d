#include "metrics/registry.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pong/common/check.h"

namespace pong::metrics {
namespace {

bool ValidName(const std::string& name, bool colon) {
  if (name.empty()) return false;
  for (size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool letter =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || (colon && c == ':');
    if (!letter && !(i > 0 && c >= '0' && c <= '9')) return false;
  }
  return true;
}

std::string LabelText(const Labels& labels, const std::string& extra_name = "",
                      const std::string& extra_value = "") {
  if (labels.empty() && extra_name.empty()) return "";
  std::string text = "{";
  for (const auto& [name, value] : labels) {
    if (text.size() > 1) text += ',';
    text += fmt::format("{}=\"{}\"", name, EscapeLabelValue(value));
  }
  if (!extra_name.empty()) {
    if (text.size() > 1) text += ',';
    text += fmt::format("{}=\"{}\"", extra_name, extra_value);
  }
  return text + "}";
}

}  // namespace

Histogram::Histogram(std::vector<double> bounds)
    : bounds_(std::move(bounds)),
      buckets_(std::make_unique<std::atomic<uint64_t>[]>(bounds_.size() + 1)) {
  P2P_CHECK_MSG(std::is_sorted(bounds_.begin(), bounds_.end()), "bucket bounds not ascending");
}

void Histogram::Observe(double value) {
  const size_t i = static_cast<size_t>(std::lower_bound(bounds_.begin(), bounds_.end(), value) -
                                       bounds_.begin());
  buckets_[i].fetch_add(1, std::memory_order_relaxed);
  sum_.fetch_add(value, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
}

std::vector<uint64_t> Histogram::CumulativeCounts() const {
  std::vector<uint64_t> counts(bounds_.size() + 1);
  uint64_t total = 0;
  for (size_t i = 0; i <= bounds_.size(); ++i) {
    total += buckets_[i].load(std::memory_order_relaxed);
    counts[i] = total;
  }
  return counts;
}

std::vector<double> ExponentialBuckets(double start, double factor, int count) {
  P2P_CHECK(start > 0 && factor > 1 && count > 0);
  std::vector<double> bounds;
  double b = start;
  for (int i = 0; i < count; ++i, b *= factor) bounds.push_back(b);
  return bounds;
}

void Registry::Add(const std::string& name, const std::string& help, Type type, Series series) {
  P2P_CHECK_MSG(ValidName(name, true), name.c_str());
  for (const auto& [label, value] : series.labels) {
    P2P_CHECK_MSG(ValidName(label, false) && label.rfind("__", 0) != 0 && label != "le",
                  label.c_str());
  }
  for (auto& family : families_) {
    if (family.name != name) continue;
    P2P_CHECK_MSG(family.type == type, "a metric name registered with two types");
    for (const auto& s : family.series) {
      P2P_CHECK_MSG(s.labels != series.labels, "a metric registered twice");
    }
    family.series.push_back(std::move(series));
    return;
  }
  families_.push_back(Family{name, help, type, {}});
  families_.back().series.push_back(std::move(series));
}

Counter& Registry::AddCounter(const std::string& name, const std::string& help,
                              const Labels& labels) {
  p2p::MutexLock lock(mu_);
  Counter& counter = counters_.emplace_back();
  Add(name, help, Type::kCounter, Series{labels, [&counter] { return counter.value(); }, {}, {}});
  return counter;
}

Gauge& Registry::AddGauge(const std::string& name, const std::string& help, const Labels& labels) {
  p2p::MutexLock lock(mu_);
  Gauge& gauge = gauges_.emplace_back();
  Add(name, help, Type::kGauge, Series{labels, [&gauge] { return gauge.value(); }, {}, {}});
  return gauge;
}

Histogram& Registry::AddHistogram(const std::string& name, const std::string& help,
                                  std::vector<double> bounds, const Labels& labels) {
  p2p::MutexLock lock(mu_);
  Histogram& histogram = histograms_.emplace_back(std::move(bounds));
  Add(name, help, Type::kHistogram,
      Series{labels, {}, histogram.bounds(), [&histogram] {
               return HistogramValue{histogram.CumulativeCounts(), histogram.sum()};
             }});
  return histogram;
}

void Registry::AddCounterFunction(const std::string& name, const std::string& help,
                                  std::function<double()> read, const Labels& labels) {
  p2p::MutexLock lock(mu_);
  Add(name, help, Type::kCounter, Series{labels, std::move(read), {}, {}});
}

void Registry::AddHistogramFunction(const std::string& name, const std::string& help,
                                    std::vector<double> bounds,
                                    std::function<HistogramValue()> read, const Labels& labels) {
  P2P_CHECK_MSG(std::is_sorted(bounds.begin(), bounds.end()), "bucket bounds not ascending");
  p2p::MutexLock lock(mu_);
  Add(name, help, Type::kHistogram, Series{labels, {}, std::move(bounds), std::move(read)});
}

void Registry::AddGaugeFunction(const std::string& name, const std::string& help,
                                std::function<double()> read, const Labels& labels) {
  p2p::MutexLock lock(mu_);
  Add(name, help, Type::kGauge, Series{labels, std::move(read), {}, {}});
}

std::string Registry::Render() const {
  p2p::MutexLock lock(mu_);
  std::string out;
  for (const auto& family : families_) {
    const char* type = family.type == Type::kCounter ? "counter"
                       : family.type == Type::kGauge ? "gauge"
                                                     : "histogram";
    out += fmt::format("# HELP {} {}\n# TYPE {} {}\n", family.name, EscapeHelp(family.help),
                       family.name, type);
    for (const auto& s : family.series) {
      if (family.type != Type::kHistogram) {
        out += fmt::format("{}{} {}\n", family.name, LabelText(s.labels), FormatValue(s.read()));
        continue;
      }
      const HistogramValue value = s.read_histogram();
      const auto& counts = value.cumulative;
      const auto& bounds = s.bounds;
      P2P_CHECK_MSG(counts.size() == bounds.size() + 1,
                    "a histogram's counts do not fit its bounds");
      for (size_t i = 0; i <= bounds.size(); ++i) {
        const std::string le = i < bounds.size() ? FormatValue(bounds[i]) : "+Inf";
        out +=
            fmt::format("{}_bucket{} {}\n", family.name, LabelText(s.labels, "le", le), counts[i]);
      }
      out += fmt::format("{}_sum{} {}\n", family.name, LabelText(s.labels), FormatValue(value.sum));
      out += fmt::format("{}_count{} {}\n", family.name, LabelText(s.labels), counts.back());
    }
  }
  return out;
}

std::string EscapeLabelValue(const std::string& value) {
  std::string out;
  for (char c : value) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

std::string EscapeHelp(const std::string& help) {
  std::string out;
  for (char c : help) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

std::string FormatValue(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  return fmt::format("{}", value);
}

}  // namespace pong::metrics
