#include "bench/bench_row.h"

#include <fmt/format.h>

#include <array>
#include <utility>

namespace pong::bench {
namespace {

constexpr std::array<std::pair<Transport, std::string_view>, 4> kTransports = {
    {{Transport::kTcp, "tcp"},
     {Transport::kIpc, "ipc"},
     {Transport::kInproc, "inproc"},
     {Transport::kEmbedded, "embedded"}}};
constexpr std::array<std::pair<Mode, std::string_view>, 3> kModes = {
    {{Mode::kLockStep, "lock-step"}, {Mode::kPipelined, "pipelined"}, {Mode::kBatch, "batch"}}};
constexpr std::array<std::pair<Frames, std::string_view>, 3> kFrames = {
    {{Frames::kPacked, "packed"},
     {Frames::kRowRuns, "row-runs"},
     {Frames::kRowDelta, "row-delta"}}};
constexpr std::array<std::pair<Security, std::string_view>, 2> kSecurity = {
    {{Security::kPlain, "plain"}, {Security::kCurve, "curve"}}};
constexpr std::array<std::pair<MetricsMode, std::string_view>, 2> kMetricsModes = {
    {{MetricsMode::kOff, "off"}, {MetricsMode::kOn, "on"}}};

template <typename E, size_t N>
std::string_view NameIn(const std::array<std::pair<E, std::string_view>, N>& names, E value) {
  for (const auto& [e, name] : names) {
    if (e == value) return name;
  }
  return "?";
}

template <typename E, size_t N>
p2p::Result<E> ParseIn(const std::array<std::pair<E, std::string_view>, N>& names,
                       std::string_view name, std::string_view option) {
  std::string valid;
  for (const auto& [e, known] : names) {
    if (known == name) return e;
    valid += fmt::format("{}{}", valid.empty() ? "" : ", ", known);
  }
  return p2p::InvalidArgument(
      fmt::format("{}: unknown value '{}' (valid: {})", option, name, valid));
}

}  // namespace

std::string_view Name(Transport transport) { return NameIn(kTransports, transport); }
std::string_view Name(Mode mode) { return NameIn(kModes, mode); }
std::string_view Name(Frames frames) { return NameIn(kFrames, frames); }
std::string_view Name(Security security) { return NameIn(kSecurity, security); }
std::string_view Name(MetricsMode metrics) { return NameIn(kMetricsModes, metrics); }

pong::v1::FrameEncoding WireEncoding(Frames frames) {
  switch (frames) {
    case Frames::kPacked:
      return pong::v1::FRAME_ENCODING_PACKED_BITS;
    case Frames::kRowRuns:
      return pong::v1::FRAME_ENCODING_ROW_RUNS;
    case Frames::kRowDelta:
      return pong::v1::FRAME_ENCODING_ROW_DELTA;
  }
  return pong::v1::FRAME_ENCODING_PACKED_BITS;
}

p2p::Result<Transport> ParseTransport(std::string_view name, std::string_view option) {
  return ParseIn(kTransports, name, option);
}
p2p::Result<Mode> ParseMode(std::string_view name, std::string_view option) {
  return ParseIn(kModes, name, option);
}
p2p::Result<Security> ParseSecurity(std::string_view name, std::string_view option) {
  return ParseIn(kSecurity, name, option);
}
p2p::Result<MetricsMode> ParseMetricsMode(std::string_view name, std::string_view option) {
  return ParseIn(kMetricsModes, name, option);
}
p2p::Result<Frames> ParseFrames(std::string_view name, std::string_view option) {
  return ParseIn(kFrames, name, option);
}

std::string Describe(const BenchRow& row) {
  const RowShape& s = row.shape;
  std::string server = "bare";
  if (row.server_threads) {
    server = *row.server_threads > 0 ? fmt::format("threads {}", *row.server_threads)
                                     : std::string("in-process server");
  }
  return fmt::format("{} {} K={} {} {}{}{}", Name(s.transport), Name(s.mode), s.k, Name(s.frames),
                     server, row.curve ? " curve" : "", row.metrics ? " metrics" : "");
}

std::vector<BenchRow> PlanRows(const std::vector<Transport>& transports,
                               const std::vector<Mode>& modes, const std::vector<int>& batch_sizes,
                               int depth, const std::vector<Frames>& frames,
                               const std::vector<int>& threads,
                               const std::vector<Security>& security,
                               const std::vector<MetricsMode>& metrics) {
  std::vector<BenchRow> rows;
  for (const Transport transport : transports) {
    for (const Mode mode : modes) {
      std::vector<int> ks = {1};
      if (mode == Mode::kPipelined) ks = {depth};
      if (mode == Mode::kBatch) ks = batch_sizes;
      for (const int k : ks) {
        for (const Frames f : frames) {
          if (mode == Mode::kPipelined && f == Frames::kRowDelta) continue;
          const RowShape shape{.transport = transport, .mode = mode, .k = k, .frames = f};
          rows.push_back({.shape = shape, .server_threads = std::nullopt, .curve = false});
          if (InProcess(transport)) {
            rows.push_back({.shape = shape, .server_threads = 0, .curve = false});
            continue;
          }
          for (const int n : threads) {
            for (const Security sec : security) {
              for (const MetricsMode m : metrics) {
                rows.push_back({.shape = shape,
                                .server_threads = n,
                                .curve = sec == Security::kCurve,
                                .metrics = m == MetricsMode::kOn});
              }
            }
          }
        }
      }
    }
  }
  return rows;
}

}  // namespace pong::bench
