// pong-downstream ENDPOINT: creates a world on the server at ENDPOINT, resets, steps until the
// episode ends (at most 2,000 steps) and checks every frame against the world's size. Prints
// what it saw and exits 0 when it all holds, 1 with the reason otherwise.
#include <cstdio>
#include <string>

#include <pong/client/client.h>
#include <pong/common/bit_frame.h>

namespace {

int Fail(const std::string& what) {
  std::fprintf(stderr, "pong-downstream: %s\n", what.c_str());
  return 1;
}

bool FrameMatches(const pong::client::Observation& observation, const pong::v1::WorldSpec& spec) {
  const p2p::BitFrameView frame = observation.frame();
  return frame.width() == static_cast<int>(spec.width()) &&
         frame.height() == static_cast<int>(spec.height()) &&
         frame.bytes().size() == p2p::PackedSize(frame.width(), frame.height());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return Fail("usage: pong-downstream ENDPOINT");
  pong::client::ClientOptions options;
  options.client_name = "pong-downstream";
  auto client = pong::client::Client::Connect(argv[1], options);
  if (!client.ok()) return Fail(client.status().message());

  auto spec = client.value().CreateWorld(pong::v1::WorldConfig{}, 7);
  if (!spec.ok()) return Fail(spec.status().message());
  const uint64_t world = spec.value().world_id();

  auto observation = client.value().Reset(world);
  if (!observation.ok()) return Fail(observation.status().message());
  if (!FrameMatches(observation.value(), spec.value()))
    return Fail("reset frame has the wrong size");

  int steps = 0;
  double hits = 0;
  while (!observation.value().episode_over() && steps < 2000) {
    const p2p::Status stepped =
        client.value().Step(world, pong::client::Action::kSteady, observation.value());
    if (!stepped.ok()) return Fail(stepped.message());
    if (!FrameMatches(observation.value(), spec.value()))
      return Fail("step frame has the wrong size");
    if (observation.value().reward > 0) hits += observation.value().reward;
    ++steps;
  }
  if (steps == 0 || observation.value().step != static_cast<uint32_t>(steps)) {
    return Fail("the world's step count does not match the steps taken");
  }
  if (const p2p::Status closed = client.value().CloseWorld(world); !closed.ok()) {
    return Fail(closed.message());
  }
  std::printf("world %llu: %dx%d frames, %d steps, %.0f hits, episode over: %s\n",
              static_cast<unsigned long long>(world), observation.value().frame().width(),
              observation.value().frame().height(), steps, hits,
              observation.value().episode_over() ? "yes" : "no");
  return 0;
}
