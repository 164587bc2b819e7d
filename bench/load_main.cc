// pong-load: the load and soak benchmark. For each client count it starts that many clients at
// once, each on its own connection and thread with its own lock-step world, steps them for a
// fixed time with random actions and reports the server's throughput under that load, each
// request's round-trip latency (p50, p99, max), the errors, and the replies that crossed to
// another client (a reply whose request id or world id is not the one its client asked for).
// Latencies are counted in histograms (to 1 us, and 0.1% above 1 ms), so a level of hours
// keeps pong-load's memory flat.
//
// It talks raw pong.v1 (WireConnection, like the conformance suite) so that a reply is checked
// as the server sent it. Output: one table row per client count, then "crossed=N errors=N";
// the exit status is 1 when any reply crossed or any client failed to start. With
// --server-public-key and --client-secret-key every client connects over CURVE.
//
// For soaks: --report-every prints an "interval" row every so many seconds (the same columns
// for that interval alone, plus the server's open worlds and, with --server-pid, its resident
// memory and descriptors), so drift within a run shows; --churn-every makes each client close
// its connection and reconnect every N steps, as the workers of a fleet come and go.

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <zmq.hpp>

#include "client/conformance/latency_histogram.h"
#include "client/conformance/wire_connection.h"
#include "client/flags/curve_key_flags.h"
#include "client/flags/number_checks.h"
#include "common/mutex.h"
#include "common/process_stats.h"
#include "pong/common/rng.h"
#include "pong/keys/curve_key.h"
#include "pong/v1/action_codec.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace v1 = pong::v1;
using pong::conformance::LatencyHistogram;
using pong::conformance::WireConnection;

// What a client does when it churns.
enum class ChurnMode {
  kSame,  // reconnects with its routing id and goes on stepping its world
  kNew,   // reconnects as a new client (a new routing id) with a new world; the old world is
          // left to the server's --disconnect-grace, as a crashed worker's is
};

struct LoadOptions {
  std::string endpoint = "tcp://127.0.0.1:5555";
  double seconds = 5;
  uint64_t seed = 1;
  int timeout_ms = 10000;
  double report_every = 0;   // seconds between interval rows; 0 = only the level rows
  uint64_t churn_every = 0;  // steps between a client's reconnects; 0 = never
  ChurnMode churn_mode = ChurnMode::kNew;
  int server_pid = 0;                       // read /proc/PID for RSS and fds; 0 = not
  std::string run_id;                       // tells this run's routing ids from another's
  pong::conformance::CurveClientKeys keys;  // all empty: plain connections
};

// What one client saw since the main thread last took its tally.
struct Tally {
  uint64_t steps = 0;
  uint64_t errors = 0;   // error replies and timeouts
  uint64_t crossed = 0;  // replies meant for another request or world
  uint64_t reconnects = 0;
  std::vector<float> latency_us;    // every request's round trip
  std::vector<float> reconnect_us;  // close to ready to step again, each reconnect
};

// What all clients saw over an interval or a whole level, in bounded memory.
struct Summary {
  uint64_t steps = 0;
  uint64_t errors = 0;
  uint64_t crossed = 0;
  uint64_t reconnects = 0;
  LatencyHistogram latency_us;
  LatencyHistogram reconnect_us;

  void Add(const Tally& tally) {
    steps += tally.steps;
    errors += tally.errors;
    crossed += tally.crossed;
    reconnects += tally.reconnects;
    for (const float us : tally.latency_us) latency_us.Add(us);
    for (const float us : tally.reconnect_us) reconnect_us.Add(us);
  }
  void Add(const Summary& other) {
    steps += other.steps;
    errors += other.errors;
    crossed += other.crossed;
    reconnects += other.reconnects;
    latency_us.Add(other.latency_us);
    reconnect_us.Add(other.reconnect_us);
  }
};

// One client's tally since the main thread last took it; the client adds under the lock.
struct ClientState {
  p2p::Mutex mutex;
  Tally interval GUARDED_BY(mutex);
  // Why the client could not start, empty when it did: written by the client's thread before
  // it ends, read once it is joined.
  std::string failure;

  Tally Take() EXCLUDES(mutex) {
    Tally taken;
    const p2p::MutexLock lock(mutex);
    std::swap(taken, interval);
    return taken;
  }
};

// Checks that `reply` answers request `id` about `world` with an observation; counts it.
void Count(const std::optional<v1::Response>& reply, uint64_t id, uint64_t world, Tally& tally) {
  if (!reply) {
    ++tally.errors;
    return;
  }
  if (reply->request_id() != id) {
    ++tally.crossed;
    return;
  }
  if (reply->has_error()) {
    ++tally.errors;
    return;
  }
  if (!reply->has_observation() || reply->observation().world_id() != world) ++tally.crossed;
}

// Says hello on `wire` and, when `seed` is set, creates a world of that seed into `world`.
// Returns why the server did not answer as it should, empty when it did.
std::string Join(WireConnection& wire, const std::string& name, std::optional<uint64_t> seed,
                 uint64_t& world) {
  v1::Request request;
  request.mutable_handshake()->set_protocol_version(v1::PROTOCOL_VERSION_1);
  request.mutable_handshake()->set_client_name(name);
  if (auto reply = wire.Call(request); !reply || !reply->has_handshake()) {
    return reply ? reply->error().message() : "no handshake reply";
  }
  if (!seed) return {};
  request.Clear();
  request.mutable_create_world()->set_seed(*seed);
  auto created = wire.Call(request);
  if (!created || !created->has_create_world()) {
    return created ? created->error().message() : "no CreateWorld reply";
  }
  world = created->create_world().spec().world_id();
  return {};
}

// One client: its world, then Steps (and a Reset at each episode end) until `stop`,
// reconnecting every options.churn_every steps.
void RunClient(zmq::context_t& context, const LoadOptions& options, int index,
               const std::atomic<bool>& go, const std::atomic<bool>& stop, ClientState& state) {
  const uint64_t client_seed = p2p::DeriveSeed(options.seed, "pong-load/world", index);
  // In kSame mode the routing id is what keeps the world across connections.
  const auto routing_id = [&] {
    return options.churn_mode == ChurnMode::kSame
               ? fmt::format("pong-load/{}/{}", options.run_id, index)
               : std::string();
  };
  auto wire = std::make_unique<WireConnection>(context, options.endpoint, zmq::socket_type::dealer,
                                               options.timeout_ms, options.keys, routing_id());
  const std::string name = fmt::format("pong-load/{}", index);
  uint64_t world = 0;
  if (std::string failure = Join(*wire, name, client_seed, world); !failure.empty()) {
    state.failure = std::move(failure);
    return;
  }
  p2p::Rng rng(p2p::DeriveSeed(options.seed, "pong-load/actions", index));
  bool need_reset = true;
  uint64_t steps_on_connection = 0;
  uint64_t worlds_made = 1;
  v1::Request request;
  while (!go) std::this_thread::yield();
  while (!stop) {
    if (options.churn_every > 0 && steps_on_connection >= options.churn_every) {
      const auto start = Clock::now();
      wire.reset();  // linger 0: the connection closes now, the world stays on the server
      wire = std::make_unique<WireConnection>(context, options.endpoint, zmq::socket_type::dealer,
                                              options.timeout_ms, options.keys, routing_id());
      std::optional<uint64_t> seed;
      if (options.churn_mode == ChurnMode::kNew) {
        seed = p2p::DeriveSeed(client_seed, "pong-load/rejoin", worlds_made++);
        need_reset = true;
      }
      const std::string failure = Join(*wire, name, seed, world);
      const float us = std::chrono::duration<float, std::micro>(Clock::now() - start).count();
      steps_on_connection = 0;
      const p2p::MutexLock lock(state.mutex);
      ++state.interval.reconnects;
      state.interval.reconnect_us.push_back(us);
      if (!failure.empty()) ++state.interval.errors;
      continue;
    }
    request.Clear();
    if (need_reset) {
      request.mutable_reset()->set_world_id(world);
    } else {
      request.mutable_step()->set_world_id(world);
      request.mutable_step()->set_action(v1::ActionToProto(
          p2p::ActionFromIndex(static_cast<int>(rng.UniformInt(p2p::kNumActions)))));
    }
    const auto start = Clock::now();
    const uint64_t id = wire->Send(request);
    const auto reply = wire->Receive();
    const float us = std::chrono::duration<float, std::micro>(Clock::now() - start).count();
    {
      const p2p::MutexLock lock(state.mutex);
      state.interval.latency_us.push_back(us);
      Count(reply, id, world, state.interval);
      if (!need_reset) ++state.interval.steps;
    }
    if (!need_reset) ++steps_on_connection;
    need_reset = reply && reply->has_observation() &&
                 (reply->observation().terminated() || reply->observation().truncated());
  }
  request.Clear();
  request.mutable_close_world()->set_world_id(world);
  wire->Call(request);
}

// The CURVE keys of the key files (none when both are empty): the client's public key is
// derived from its secret key.
p2p::Status LoadKeys(const pong::client::CurveKeyFiles& files,
                     pong::conformance::CurveClientKeys& keys) {
  pong::client::ClientOptions loaded;
  if (auto s = pong::client::LoadCurveKeys(files, loaded); !s.ok()) return s;
  if (loaded.client_secret_key.empty()) return p2p::Status::Ok();
  auto client_public = pong::keys::PublicKeyOf(loaded.client_secret_key);
  if (!client_public.ok()) return client_public.status();
  keys = {loaded.server_public_key, *client_public, loaded.client_secret_key};
  return p2p::Status::Ok();
}

// The columns a level row and an interval row share, for `summary` over `seconds`.
std::string Columns(const Summary& summary, double seconds) {
  return fmt::format(
      "{:>12.0f} {:>10.0f} {:>10.0f} {:>10.0f} {:>8} {:>8} {:>10} {:>10.0f} {:>10.0f}",
      static_cast<double>(summary.steps) / seconds, summary.latency_us.Quantile(0.5),
      summary.latency_us.Quantile(0.99), summary.latency_us.max(), summary.errors, summary.crossed,
      summary.reconnects, summary.reconnect_us.Quantile(0.5), summary.reconnect_us.max());
}

// The names of those columns.
std::string ColumnNames() {
  return fmt::format("{:>12} {:>10} {:>10} {:>10} {:>8} {:>8} {:>10} {:>10} {:>10}", "steps/s",
                     "p50_us", "p99_us", "max_us", "errors", "crossed", "reconnects", "rc_p50_us",
                     "rc_max_us");
}

// What the server says about itself at an interval's end: its open worlds (ListWorlds over a
// connection of its own; "-" when the server refuses every client's list, as a CURVE server
// does to a key not in --operator-keys), and with a pid its resident memory and descriptors.
class ServerWatch {
 public:
  ServerWatch(zmq::context_t& context, const LoadOptions& options)
      : wire_(context, options.endpoint, zmq::socket_type::dealer, options.timeout_ms,
              options.keys),
        pid_(options.server_pid) {
    uint64_t unused = 0;
    Join(wire_, "pong-load/watch", std::nullopt, unused);
  }

  std::string Columns() {
    v1::Request request;
    request.mutable_list_worlds()->set_all_clients(true);
    const auto reply = wire_.Call(request);
    const std::string worlds = reply && reply->has_list_worlds()
                                   ? std::to_string(reply->list_worlds().worlds_size())
                                   : "-";
    const auto rss = pid_ > 0 ? p2p::ResidentBytes(pid_) : std::nullopt;
    const auto fds = pid_ > 0 ? p2p::OpenFds(pid_) : std::nullopt;
    return fmt::format("{:>7} {:>8} {:>6}", worlds, rss ? std::to_string(*rss / 1024) : "-",
                       fds ? std::to_string(*fds) : "-");
  }

 private:
  WireConnection wire_;
  int pid_;
};

}  // namespace

int main(int argc, char** argv) try {
  LoadOptions options;
  std::vector<int> client_counts = {16, 64, 256};
  CLI::App app{
      "pong-load: steps/s, latency and errors of a server under many concurrent clients, and a "
      "check that no reply reaches the wrong client"};
  pong::client::ReadableFlagErrors(app);
  app.add_option("--server", options.endpoint, "The server's request endpoint")
      ->capture_default_str();
  app.add_option("--clients", client_counts, "Client counts to run, one level each")
      ->delimiter(',')
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  app.add_option("--seconds", options.seconds, "Timed seconds per level (a soak: hours)")
      ->check(CLI::Range(0.1, 1e6))
      ->capture_default_str();
  app.add_option("--seed", options.seed, "Seeds the worlds and the random actions")
      ->capture_default_str();
  app.add_option("--timeout-ms", options.timeout_ms, "A reply later than this counts as an error")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  app.add_option("--report-every", options.report_every,
                 "Seconds between interval rows (steps/s, latency, errors, reconnects of that "
                 "interval; the server's worlds, RSS and fds); 0 = the level rows only")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_option("--churn-every", options.churn_every,
                 "Each client closes its connection and reconnects every this many steps; "
                 "0 = never")
      ->capture_default_str();
  const std::map<std::string, ChurnMode> churn_modes{{"same", ChurnMode::kSame},
                                                     {"new", ChurnMode::kNew}};
  app.add_option("--churn-mode", options.churn_mode,
                 "same: reconnect with the same routing id and keep stepping the world; new: "
                 "reconnect as a new client with a new world, leaving the old one to the "
                 "server's --disconnect-grace (default: new)")
      ->transform(CLI::CheckedTransformer(churn_modes, CLI::ignore_case));
  app.add_option("--server-pid", options.server_pid,
                 "The server's process id on this machine: interval rows show its resident "
                 "memory (kB) and open descriptors from /proc")
      ->check(pong::client::WholeAtLeast(1));
  pong::client::CurveKeyFiles key_files;
  pong::client::AddCurveKeyFlags(app, key_files);
  CLI11_PARSE(app, argc, argv);
  if (auto s = LoadKeys(key_files, options.keys); !s.ok()) {
    fmt::print(stderr, "pong-load: {}\n", s.message());
    return 2;
  }
  options.run_id = fmt::format("{:08x}", std::random_device{}());

  fmt::print("{:>8} {}\n", "clients", ColumnNames());
  if (options.report_every > 0) {
    fmt::print("interval {:>8} {:>8} {} {:>7} {:>8} {:>6}\n", "at_s", "clients", ColumnNames(),
               "worlds", "rss_kB", "fds");
  }
  std::fflush(stdout);
  uint64_t crossed = 0;
  uint64_t errors = 0;
  bool failed = false;
  zmq::context_t context;
  std::optional<ServerWatch> watch;
  if (options.report_every > 0) watch.emplace(context, options);
  for (const int count : client_counts) {
    std::vector<ClientState> states(static_cast<size_t>(count));
    std::atomic<bool> go{false};
    std::atomic<bool> stop{false};
    std::vector<std::thread> threads;
    threads.reserve(states.size());
    for (int i = 0; i < count; ++i) {
      threads.emplace_back(RunClient, std::ref(context), std::cref(options), i, std::cref(go),
                           std::cref(stop), std::ref(states[static_cast<size_t>(i)]));
    }
    Summary total;
    const auto take_all = [&] {
      Summary interval;
      for (ClientState& s : states) interval.Add(s.Take());
      total.Add(interval);
      return interval;
    };
    const auto start = Clock::now();
    const auto end = start + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(options.seconds));
    go = true;
    // The clients' samples go into the level's histograms at least once a second, so that
    // pong-load's memory stays flat however long the level runs.
    const auto every = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(options.report_every > 0 ? options.report_every : 1.0));
    for (auto last = start; last + every < end;) {
      std::this_thread::sleep_until(last + every);
      const Summary interval = take_all();
      const auto now = Clock::now();
      const double at = std::chrono::duration<double>(now - start).count();
      const double seconds = std::chrono::duration<double>(now - last).count();
      last = now;
      if (options.report_every == 0) continue;
      fmt::print("interval {:>8.1f} {:>8} {} {}\n", at, count, Columns(interval, seconds),
                 watch->Columns());
      std::fflush(stdout);
    }
    std::this_thread::sleep_until(end);
    stop = true;
    for (auto& t : threads) t.join();
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    take_all();

    int not_started = 0;
    for (const ClientState& s : states) {
      if (!s.failure.empty() && not_started++ == 0) {
        fmt::print(stderr, "pong-load: a client could not start: {}\n", s.failure);
      }
    }
    fmt::print("{:>8} {}\n", count, Columns(total, seconds));
    std::fflush(stdout);
    if (not_started > 0) {
      fmt::print(stderr,
                 "pong-load: {} of {} clients could not start (is a server listening at {}? "
                 "does it allow {} worlds?)\n",
                 not_started, count, options.endpoint, count);
      failed = true;
    }
    crossed += total.crossed;
    errors += total.errors;
  }
  fmt::print("crossed={} errors={}\n", crossed, errors);
  return crossed == 0 && !failed ? 0 : 1;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  std::fprintf(stderr, "pong-load: %s\n", e.what());
  return 1;
}
