// pong-step-rate: measures how many world-steps per second the C++ client (pong::client) makes
// against a server, decoding every frame: lock-step Step round trips on one world, or with
// --batch K, K worlds stepped by one RunBatch per step (a world whose episode ended is reset
// by its item of the next batch). The Python counterparts are client/python/bench/step_rate.py
// and vector_rate.py, which run this tool side by side on the same server.
//
// Output: "cpp_client steps=N seconds=T steps_per_second=R cpu_us_per_step=C", N counting
// world-steps and C being this process's CPU time (all threads, including ZeroMQ's I/O thread)
// per world-step: the client's own cost, apart from the server and the scheduler.

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "client/flags/curve_key_flags.h"
#include "client/flags/number_checks.h"
#include "pong/client/client.h"
#include "pong/common/rng.h"

int main(int argc, char** argv) try {
  std::string endpoint = "tcp://127.0.0.1:5555";
  int steps = 20000;
  int warmup = 500;
  uint64_t seed = 1;
  CLI::App app{"pong-step-rate: Step round trips per second of the C++ client"};
  pong::client::ReadableFlagErrors(app);
  app.add_option("--server", endpoint, "The server's request endpoint")->capture_default_str();
  app.add_option("--steps", steps, "Timed steps")
      ->capture_default_str()
      ->check(pong::client::WholeAtLeast(1));
  app.add_option("--warmup", warmup, "Untimed steps first")
      ->capture_default_str()
      ->check(pong::client::WholeAtLeast(0));
  app.add_option("--seed", seed, "World seed; also seeds the random actions")
      ->capture_default_str()
      ->check(pong::client::UnsignedWhole());
  int batch = 0;
  app.add_option("--batch", batch,
                 "Step this many worlds (seeds seed, seed + 1, ...) with one RunBatch per step; "
                 "0 = lock-step Step requests on one world. --steps and --warmup count "
                 "world-steps")
      ->capture_default_str()
      ->check(pong::client::WholeAtLeast(0));
  int encoding = pong::v1::FRAME_ENCODING_PACKED_BITS;
  app.add_option("--encoding", encoding,
                 "Frame encoding, a pong.v1.FrameEncoding value (1 = PACKED_BITS, 2 = BYTES, "
                 "3 = ROW_RUNS, 4 = ROW_DELTA: the rows changed since the world's previous "
                 "frame, drawn onto it, from a server that lists it)")
      ->capture_default_str()
      ->check(
          CLI::IsMember({pong::v1::FRAME_ENCODING_PACKED_BITS, pong::v1::FRAME_ENCODING_BYTES,
                         pong::v1::FRAME_ENCODING_ROW_RUNS, pong::v1::FRAME_ENCODING_ROW_DELTA}));
  int busy_poll_us = 0;
  app.add_option("--busy-poll-us", busy_poll_us,
                 "Spin this many microseconds on non-blocking receives before each blocking "
                 "wait for a reply (ClientOptions::busy_poll_us; 0 = block at once)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  pong::client::CurveKeyFiles key_files;
  pong::client::AddCurveKeyFlags(app, key_files);
  CLI11_PARSE(app, argc, argv);

  pong::client::ClientOptions client_options{.client_name = "pong-step-rate",
                                             .busy_poll_us = busy_poll_us};
  if (auto s = pong::client::LoadCurveKeys(key_files, client_options); !s.ok()) {
    fmt::print(stderr, "pong-step-rate: {}\n", s.message());
    return 1;
  }
  auto client = pong::client::Client::Connect(endpoint, client_options);
  if (!client.ok()) {
    fmt::print(stderr, "pong-step-rate: {}\n", client.status().message());
    return 1;
  }
  const auto wire_encoding = static_cast<pong::v1::FrameEncoding>(encoding);
  const int worlds = batch == 0 ? 1 : batch;
  // Whole batches only: each count rounded up to a multiple of K.
  steps = (steps + worlds - 1) / worlds * worlds;
  warmup = (warmup + worlds - 1) / worlds * worlds;
  std::vector<uint64_t> world_ids;
  for (int i = 0; i < worlds; ++i) {
    const auto spec = client->CreateWorld({}, seed + static_cast<uint64_t>(i), wire_encoding);
    if (!spec.ok()) {
      fmt::print(stderr, "pong-step-rate: {}\n", spec.status().message());
      return 1;
    }
    world_ids.push_back(spec->world_id());
  }
  p2p::Rng rng(p2p::DeriveSeed(seed, "pong-step-rate/actions"));
  const auto random_action = [&rng] {
    return static_cast<pong::client::Action>(rng.UniformInt(3));
  };
  // Lock-step: one world's observation. Batched: one item and one result per world.
  pong::client::Observation obs;
  std::vector<pong::client::BatchItem> items;
  std::vector<pong::client::BatchResult> results;
  // Sends one request (a Reset or Step, or a Batch of K items); false on any error.
  const auto send = [&](bool reset) {
    p2p::Status status;
    if (batch == 0) {
      status = reset ? client->Reset(world_ids[0], std::nullopt, obs)
                     : client->Step(world_ids[0], random_action(), obs);
    } else {
      for (size_t i = 0; i < items.size(); ++i) {
        items[i] = reset || results[i].observation.episode_over()
                       ? pong::client::BatchItem::Reset(world_ids[i])
                       : pong::client::BatchItem::Step(world_ids[i], random_action());
      }
      status = client->RunBatch(items, results);
      for (size_t i = 0; status.ok() && i < results.size(); ++i) status = results[i].status;
    }
    if (!status.ok()) fmt::print(stderr, "pong-step-rate: {}\n", status.message());
    return status.ok();
  };
  items.resize(static_cast<size_t>(worlds));
  results.resize(static_cast<size_t>(worlds));
  if (!send(true)) return 1;
  // Runs n world-steps (random actions, resetting at episode ends); false on an error.
  const auto run = [&](int n) {
    for (int i = 0; i < n; i += worlds) {
      if (batch == 0 && obs.episode_over() && !send(true)) return false;
      if (!send(false)) return false;
    }
    return true;
  };
  if (!run(warmup)) return 1;
  const std::clock_t cpu_start = std::clock();
  const auto start = std::chrono::steady_clock::now();
  if (!run(steps)) return 1;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double cpu_seconds = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  fmt::print("cpp_client steps={} seconds={:.3f} steps_per_second={:.0f} cpu_us_per_step={:.1f}\n",
             steps, seconds, steps / seconds, 1e6 * cpu_seconds / steps);
  for (const uint64_t id : world_ids) (void)client->CloseWorld(id);
  return 0;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  std::fprintf(stderr, "pong-step-rate: %s\n", e.what());
  return 1;
}
