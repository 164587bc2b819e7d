// pong-load: the load and soak benchmark. For each client count it starts that many clients at
// once, each on its own connection and thread with its own lock-step world, steps them for a
// fixed time with random actions and reports the server's throughput under that load, each
// request's round-trip latency (p50, p99, max), the errors, and the replies that crossed to
// another client (a reply whose request id or world id is not the one its client asked for).
//
// It talks raw pong.v1 (WireConnection, like the conformance suite) so that a reply is checked
// as the server sent it. Output: one table row per client count, then "crossed=N errors=N";
// the exit status is 1 when any reply crossed or any client failed to start. With
// --server-public-key and --client-secret-key every client connects over CURVE.

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <zmq.hpp>

#include "client/conformance/wire_connection.h"
#include "client/curve_key_flags.h"
#include "common/rng.h"
#include "keys/curve_key.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace v1 = pong::v1;
using pong::conformance::WireConnection;

struct LoadOptions {
  std::string endpoint = "tcp://127.0.0.1:5555";
  double seconds = 5;
  uint64_t seed = 1;
  int timeout_ms = 10000;
  pong::conformance::CurveClientKeys keys;  // all empty: plain connections
};

// What one client saw.
struct ClientTally {
  uint64_t steps = 0;
  uint64_t errors = 0;   // error replies and timeouts
  uint64_t crossed = 0;  // replies meant for another request or world
  std::vector<float> latency_us;
  std::string failure;  // why the client could not start, empty when it did
};

// Checks that `reply` answers request `id` about `world` with an observation; counts it.
void Tally(const std::optional<v1::Response>& reply, uint64_t id, uint64_t world,
           ClientTally& tally) {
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

// One client: its world, then Steps (and a Reset at each episode end) until `stop`.
void RunClient(zmq::context_t& context, const LoadOptions& options, int index,
               const std::atomic<bool>& go, const std::atomic<bool>& stop, ClientTally& tally) {
  WireConnection wire(context, options.endpoint, zmq::socket_type::dealer, options.timeout_ms,
                      options.keys);
  v1::Request request;
  request.mutable_handshake()->set_protocol_version(v1::PROTOCOL_VERSION_1);
  request.mutable_handshake()->set_client_name(fmt::format("pong-load/{}", index));
  if (auto reply = wire.Call(request); !reply || !reply->has_handshake()) {
    tally.failure = reply ? reply->error().message() : "no handshake reply";
    return;
  }
  const uint64_t world_seed = p2p::DeriveSeed(options.seed, "pong-load/world", index);
  request.Clear();
  request.mutable_create_world()->set_seed(world_seed);
  auto created = wire.Call(request);
  if (!created || !created->has_create_world()) {
    tally.failure = created ? created->error().message() : "no CreateWorld reply";
    return;
  }
  const uint64_t world = created->create_world().spec().world_id();
  p2p::Rng rng(p2p::DeriveSeed(options.seed, "pong-load/actions", index));
  bool need_reset = true;
  while (!go) std::this_thread::yield();
  while (!stop) {
    request.Clear();
    if (need_reset) {
      request.mutable_reset()->set_world_id(world);
    } else {
      request.mutable_step()->set_world_id(world);
      request.mutable_step()->set_action(static_cast<v1::Action>(1 + rng.UniformInt(3)));
    }
    const auto start = Clock::now();
    const uint64_t id = wire.Send(request);
    const auto reply = wire.Receive();
    tally.latency_us.push_back(
        std::chrono::duration<float, std::micro>(Clock::now() - start).count());
    Tally(reply, id, world, tally);
    if (!need_reset) ++tally.steps;
    need_reset = reply && reply->has_observation() &&
                 (reply->observation().terminated() || reply->observation().truncated());
  }
  request.Clear();
  request.mutable_close_world()->set_world_id(world);
  wire.Call(request);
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

float Quantile(std::vector<float>& sorted, double q) {
  if (sorted.empty()) return 0;
  const size_t i = std::min(sorted.size() - 1, static_cast<size_t>(q * sorted.size()));
  return sorted[i];
}

}  // namespace

int main(int argc, char** argv) {
  LoadOptions options;
  std::vector<int> client_counts = {16, 64, 256};
  CLI::App app{
      "pong-load: steps/s, latency and errors of a server under many concurrent clients, and a "
      "check that no reply reaches the wrong client"};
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
  pong::client::CurveKeyFiles key_files;
  pong::client::AddCurveKeyFlags(app, key_files);
  CLI11_PARSE(app, argc, argv);
  if (auto s = LoadKeys(key_files, options.keys); !s.ok()) {
    fmt::print(stderr, "pong-load: {}\n", s.message());
    return 2;
  }

  fmt::print("{:>8} {:>12} {:>10} {:>10} {:>10} {:>8} {:>8}\n", "clients", "steps/s", "p50_us",
             "p99_us", "max_us", "errors", "crossed");
  uint64_t crossed = 0;
  uint64_t errors = 0;
  bool failed = false;
  zmq::context_t context;
  for (const int count : client_counts) {
    std::vector<ClientTally> tallies(static_cast<size_t>(count));
    std::atomic<bool> go{false};
    std::atomic<bool> stop{false};
    std::vector<std::thread> threads;
    threads.reserve(tallies.size());
    for (int i = 0; i < count; ++i) {
      threads.emplace_back(RunClient, std::ref(context), std::cref(options), i, std::cref(go),
                           std::cref(stop), std::ref(tallies[static_cast<size_t>(i)]));
    }
    const auto start = Clock::now();
    go = true;
    std::this_thread::sleep_for(std::chrono::duration<double>(options.seconds));
    stop = true;
    for (auto& t : threads) t.join();
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();

    ClientTally total;
    int not_started = 0;
    for (ClientTally& t : tallies) {
      if (!t.failure.empty() && not_started++ == 0) {
        fmt::print(stderr, "pong-load: a client could not start: {}\n", t.failure);
      }
      total.steps += t.steps;
      total.errors += t.errors;
      total.crossed += t.crossed;
      total.latency_us.insert(total.latency_us.end(), t.latency_us.begin(), t.latency_us.end());
    }
    std::sort(total.latency_us.begin(), total.latency_us.end());
    fmt::print("{:>8} {:>12.0f} {:>10.0f} {:>10.0f} {:>10.0f} {:>8} {:>8}\n", count,
               static_cast<double>(total.steps) / seconds, Quantile(total.latency_us, 0.5),
               Quantile(total.latency_us, 0.99),
               total.latency_us.empty() ? 0.0f : total.latency_us.back(), total.errors,
               total.crossed);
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
}
