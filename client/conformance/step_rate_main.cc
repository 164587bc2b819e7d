// pong-step-rate: measures how many lock-step Step round trips per second the C++ client
// (pong::client) makes against a server, decoding every frame. The Python counterpart is
// client/python/bench/step_rate.py, which runs this tool side by side.
//
// Output: "cpp_client steps=N seconds=T steps_per_second=R cpu_us_per_step=C", C being this
// process's CPU time (all threads, including ZeroMQ's I/O thread) per step: the client's own
// cost, apart from the server and the scheduler.

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <ctime>
#include <string>

#include "client/client.h"
#include "common/rng.h"

int main(int argc, char** argv) {
  std::string endpoint = "tcp://127.0.0.1:5555";
  int steps = 20000;
  int warmup = 500;
  uint64_t seed = 1;
  CLI::App app{"pong-step-rate: Step round trips per second of the C++ client"};
  app.add_option("--server", endpoint, "The server's request endpoint")->capture_default_str();
  app.add_option("--steps", steps, "Timed steps")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--warmup", warmup, "Untimed steps first")->capture_default_str();
  app.add_option("--seed", seed, "World seed; also seeds the random actions")
      ->capture_default_str();
  std::string server_public_key_file;
  std::string client_secret_key_file;
  app.add_option("--server-public-key", server_public_key_file,
                 "CURVE: the server's public key file (its PREFIX.pub; docs/SECURITY.md)");
  app.add_option("--client-secret-key", client_secret_key_file,
                 "CURVE: this client's secret key file (PREFIX.key of pong-keygen)");
  CLI11_PARSE(app, argc, argv);

  pong::client::ClientOptions client_options{.client_name = "pong-step-rate"};
  if (auto s = pong::client::LoadCurveKeys(server_public_key_file, client_secret_key_file,
                                           client_options);
      !s.ok()) {
    fmt::print(stderr, "pong-step-rate: {}\n", s.message());
    return 1;
  }
  auto client = pong::client::Client::Connect(endpoint, client_options);
  if (!client.ok()) {
    fmt::print(stderr, "pong-step-rate: {}\n", client.status().message());
    return 1;
  }
  const auto spec = client->CreateWorld({}, seed);
  if (!spec.ok()) {
    fmt::print(stderr, "pong-step-rate: {}\n", spec.status().message());
    return 1;
  }
  const uint64_t world = spec->world_id();
  auto first = client->Reset(world);
  if (!first.ok()) {
    fmt::print(stderr, "pong-step-rate: {}\n", first.status().message());
    return 1;
  }
  pong::client::Observation obs = std::move(*first);
  p2p::Rng rng(p2p::DeriveSeed(seed, "pong-step-rate/actions"));
  // Runs n steps (random actions, resetting at episode ends); false on an error.
  auto run = [&](int n) {
    for (int i = 0; i < n; ++i) {
      if (obs.episode_over()) {
        auto reset = client->Reset(world);
        if (!reset.ok()) return false;
        obs = std::move(*reset);
      }
      const auto action = static_cast<pong::client::Action>(rng.UniformInt(3));
      if (auto status = client->Step(world, action, obs); !status.ok()) {
        fmt::print(stderr, "pong-step-rate: {}\n", status.message());
        return false;
      }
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
  (void)client->CloseWorld(world);
  return 0;
}
