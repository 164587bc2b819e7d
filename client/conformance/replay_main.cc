// pong-replay: plays a seeded action script through the C++ client (pong::client) and prints
// every observation, so other clients can be compared with it byte for byte.
//
// Output: one line per observation (the reset, then each step; a new reset whenever an
// episode ends): "<episode> <step> <reward> <terminated> <truncated> <frame hex>", the frame
// as lowercase hex of its PACKED_BITS bytes (whatever the wire encoding was).

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "client/flags/curve_key_flags.h"
#include "pong/client/client.h"

namespace {

void Print(std::FILE* out, const pong::client::Observation& obs) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(obs.frame().bytes().size() * 2);
  for (uint8_t b : obs.frame().bytes()) {
    hex.push_back(kHex[b >> 4]);
    hex.push_back(kHex[b & 15]);
  }
  fmt::print(out, "{} {} {} {:d} {:d} {}\n", obs.episode, obs.step, obs.reward, obs.terminated,
             obs.truncated, hex);
}

}  // namespace

int main(int argc, char** argv) try {
  std::string endpoint = "tcp://127.0.0.1:5555";
  uint64_t seed = 0;
  std::vector<int> actions;
  uint32_t max_steps = 0;
  bool bytes_encoding = false;
  std::string out_path;
  CLI::App app{
      "pong-replay: plays an action script on a new world with the C++ client and "
      "prints each observation (episode step reward terminated truncated frame-hex)"};
  app.add_option("--server", endpoint, "The server's request endpoint")->capture_default_str();
  app.add_option("--seed", seed, "The world's seed")->capture_default_str();
  app.add_option("--actions", actions, "Action indices, 0 = up, 1 = down, 2 = steady")
      ->delimiter(',')
      ->check(CLI::Range(0, 2));
  app.add_option("--max-steps", max_steps, "Override the step cap (0 = server default)");
  app.add_flag("--bytes", bytes_encoding, "Ask for the BYTES frame encoding on the wire");
  app.add_option("--out", out_path, "Write here instead of standard output");
  pong::client::CurveKeyFiles key_files;
  pong::client::AddCurveKeyFlags(app, key_files);
  CLI11_PARSE(app, argc, argv);

  pong::client::ClientOptions client_options{.client_name = "pong-replay"};
  if (auto s = pong::client::LoadCurveKeys(key_files, client_options); !s.ok()) {
    fmt::print(stderr, "pong-replay: {}\n", s.message());
    return 1;
  }
  auto client = pong::client::Client::Connect(endpoint, client_options);
  if (!client.ok()) {
    fmt::print(stderr, "pong-replay: {}\n", client.status().message());
    return 1;
  }
  pong::v1::WorldConfig overrides;
  if (max_steps > 0) overrides.set_max_steps(max_steps);
  const auto spec = client->CreateWorld(
      overrides, seed,
      bytes_encoding ? pong::v1::FRAME_ENCODING_BYTES : pong::v1::FRAME_ENCODING_PACKED_BITS);
  if (!spec.ok()) {
    fmt::print(stderr, "pong-replay: {}\n", spec.status().message());
    return 1;
  }
  std::FILE* out = out_path.empty() ? stdout : std::fopen(out_path.c_str(), "w");
  if (out == nullptr) {
    fmt::print(stderr, "pong-replay: cannot write {}\n", out_path);
    return 1;
  }
  const uint64_t world = spec->world_id();
  auto obs = client->Reset(world);
  int status = 0;
  if (obs.ok()) Print(out, *obs);
  for (size_t i = 0; obs.ok() && i < actions.size(); ++i) {
    if (obs->episode_over()) {
      obs = client->Reset(world);
      if (!obs.ok()) break;
      Print(out, *obs);
    }
    auto next = client->Step(world, static_cast<pong::client::Action>(actions[i]));
    if (!next.ok()) {
      obs = next.status();
      break;
    }
    obs = std::move(next);
    Print(out, *obs);
  }
  if (!obs.ok()) {
    fmt::print(stderr, "pong-replay: {}\n", obs.status().message());
    status = 1;
  }
  if (out != stdout) std::fclose(out);
  (void)client->CloseWorld(world);
  return status;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  std::fprintf(stderr, "pong-replay: %s\n", e.what());
  return 1;
}
