// fuzz-corpus-recorder DIR: records the seed corpus of the fuzz targets (tests/fuzz/corpus)
// from a real session: it starts the real pong-server binary (with --ground-truth), sends it
// scripted sessions of requests over a RequestChannel, and writes into DIR
//   world_service/<session>   the session's serialized requests (records.h), as sent but for
//                             the world ids: the n-th world created is named n, as the fuzzer
//                             expects (world_service_fuzzer.cc maps n to its n-th world);
//   client_reply/<reply>      0 then one serialized Response per kind of reply received, 1
//                             then a streamed StreamFrame, 2 then a bare frame;
//   perception/<run>          a perception_fuzzer header and the frames of a small world;
//   python_batch_reply/<reply> each of those serialized Responses as received.
// The worlds are small (48 x 40) so that the corpus stays a few kilobytes and the fuzzers run
// fast. Run it again after a protocol change and commit the result.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "pong/client/client.h"
#include "pong/client/request_channel.h"
#include "pong/client/stream_subscriber.h"
#include "pong/v1/pong.pb.h"
#include "tests/fuzz/records.h"
#include "tests/support/server_process.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = pong::v1;

v1::WorldConfig SmallWorld() {
  v1::WorldConfig config;
  config.set_width(48);
  config.set_height(40);
  config.set_wall_thickness(1);
  config.set_paddle_width(2);
  config.set_paddle_height(8);
  config.set_paddle_margin(3);
  config.set_puck_size(2);
  config.set_puck_speed_x(2);
  config.set_max_steps(60);
  return config;
}

v1::Request Handshake() {
  v1::Request r;
  r.mutable_handshake()->set_protocol_version(v1::PROTOCOL_VERSION_1);
  r.mutable_handshake()->set_client_name("fuzz-corpus-recorder");
  return r;
}

v1::Request Create(v1::FrameEncoding encoding, double tick_rate_hz = 0) {
  v1::Request r;
  *r.mutable_create_world()->mutable_config() = SmallWorld();
  r.mutable_create_world()->set_seed(7);
  r.mutable_create_world()->set_encoding(encoding);
  r.mutable_create_world()->set_tick_rate_hz(tick_rate_hz);
  return r;
}

v1::Request Reset(uint64_t world) {
  v1::Request r;
  r.mutable_reset()->set_world_id(world);
  r.mutable_reset()->set_seed(3);
  return r;
}

v1::Request Step(uint64_t world, v1::Action action) {
  v1::Request r;
  r.mutable_step()->set_world_id(world);
  r.mutable_step()->set_action(action);
  return r;
}

v1::Request Close(uint64_t world) {
  v1::Request r;
  r.mutable_close_world()->set_world_id(world);
  return r;
}

v1::Request List() {
  v1::Request r;
  r.mutable_list_worlds();
  return r;
}

v1::Request GroundTruth(uint64_t world) {
  v1::Request r;
  r.mutable_get_ground_truth()->set_world_id(world);
  return r;
}

// Resets, or steps with `action`, of each of `worlds`.
v1::Request BatchOf(const std::vector<uint64_t>& worlds, v1::Action action) {
  v1::Request r;
  for (const uint64_t world : worlds) {
    v1::BatchItem* item = r.mutable_batch()->add_items();
    if (action == v1::ACTION_UNSPECIFIED) {
      item->mutable_reset()->set_world_id(world);
    } else {
      item->mutable_step()->set_world_id(world);
      item->mutable_step()->set_action(action);
    }
  }
  return r;
}

v1::Request Batch(uint64_t world) {
  v1::Request r;
  v1::Batch* batch = r.mutable_batch();
  batch->add_items()->mutable_reset()->set_world_id(world);
  for (v1::Action action : {v1::ACTION_UP, v1::ACTION_DOWN, v1::ACTION_STEADY}) {
    v1::Step* step = batch->add_items()->mutable_step();
    step->set_world_id(world);
    step->set_action(action);
  }
  batch->add_items()->mutable_step()->set_world_id(987654321);  // no such world
  return r;
}

v1::Action ActionAt(int i) {
  constexpr v1::Action kActions[] = {v1::ACTION_UP, v1::ACTION_UP, v1::ACTION_DOWN,
                                     v1::ACTION_STEADY, v1::ACTION_DOWN};
  return kActions[i % 5];
}

void Write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

// Sends requests over one connection, appending them to a session.
class Recorder {
 public:
  // Keeps the first reply of each kind in `replies`, which must outlive the recorder.
  Recorder(pong::client::Client& client, std::map<std::string, std::string>& replies)
      : channel_(client), replies_(replies) {}

  // Sends `request`, appends it to `session` (its world ids by creation order) and returns the
  // reply.
  v1::Response Send(v1::Request request, std::string& session) {
    auto id = channel_.Send(request);
    if (!id.ok()) Fail(id.status().message());
    std::string bytes;
    Numbered(request).SerializeToString(&bytes);
    pong::fuzz::AppendRecord(bytes, session);
    auto reply = channel_.Receive();
    if (!reply.ok()) Fail(reply.status().message());
    if (reply->has_create_world()) {
      const uint64_t created = reply->create_world().spec().world_id();
      ordinals_.emplace(created, ordinals_.size() + 1);
    }
    std::string name = v1::Response::descriptor()
                           ->FindFieldByNumber(static_cast<int>(reply->result_case()))
                           ->name();
    if (reply->has_error()) name += "-" + v1::ErrorCode_Name(reply->error().code());
    if (reply->has_observation()) {
      name += "-" + v1::FrameEncoding_Name(reply->observation().frame().encoding());
    }
    if (reply->has_batch()) {  // the encodings of its observations, -ERROR for an error item
      for (const v1::BatchResult& result : reply->batch().results()) {
        name += result.has_error()
                    ? std::string("-ERROR")
                    : "-" + v1::FrameEncoding_Name(result.observation().frame().encoding())
                                .substr(std::string("FRAME_ENCODING_").size());
      }
    }
    if (!replies_.contains(name)) reply->SerializeToString(&replies_[name]);
    return *std::move(reply);
  }

  [[noreturn]] static void Fail(const std::string& message) {
    std::fprintf(stderr, "fuzz-corpus-recorder: %s\n", message.c_str());
    std::exit(1);
  }

 private:
  // `request` with each world id this connection created replaced by its creation ordinal.
  v1::Request Numbered(v1::Request request) const {
    const auto map = [this](auto* message) {
      if (const auto it = ordinals_.find(message->world_id()); it != ordinals_.end()) {
        message->set_world_id(it->second);
      }
    };
    if (request.has_reset()) map(request.mutable_reset());
    if (request.has_step()) map(request.mutable_step());
    if (request.has_close_world()) map(request.mutable_close_world());
    if (request.has_get_ground_truth()) map(request.mutable_get_ground_truth());
    if (request.has_batch()) {
      for (auto& item : *request.mutable_batch()->mutable_items()) {
        if (item.has_reset()) map(item.mutable_reset());
        if (item.has_step()) map(item.mutable_step());
      }
    }
    return request;
  }

  std::map<uint64_t, uint64_t> ordinals_;  // a created world's id -> 1, 2, ... in order
  pong::client::RequestChannel channel_;
  std::map<std::string, std::string>& replies_;
};

// A perception_fuzzer header (perception_fuzzer.cc) for frames of width x height: 4 background
// frames, 41 tracking frames, persistence 2, change_confirmation 3, an episode every 31 frames,
// min_presence 0.5, and `flags` (connectivity, track_through_contact).
std::string PerceptionHeader(int width, int height, uint8_t flags) {
  return {static_cast<char>(width - 1),
          static_cast<char>(height - 1),
          static_cast<char>(flags),
          3,
          40,
          2 | (2 << 2),
          30,
          9};
}

// Runs `script` against a fresh server, so that its world ids are those a fresh service
// gives (the fuzzer replays each session into a fresh one), and writes the session's requests
// to `path`.
template <typename Script>
void RecordSession(const fs::path& path, std::map<std::string, std::string>& replies,
                   Script script) {
  auto server = pong::testing::ServerProcess::Start({"--ground-truth"});
  if (!server.ok()) Recorder::Fail(server.status().message());
  auto client = pong::client::Client::Connect(server->endpoint());
  if (!client.ok()) Recorder::Fail(client.status().message());
  Recorder recorder(*client, replies);
  std::string session;
  script(*server, recorder, session);
  Write(path, session);
}

uint64_t WorldOf(const v1::Response& reply) { return reply.create_world().spec().world_id(); }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR (e.g. tests/fuzz/corpus)\n", argv[0]);
    return 2;
  }
  const fs::path dir = argv[1];
  std::map<std::string, std::string> replies;
  std::string frames;
  std::string first_frame;
  std::optional<v1::StreamFrame> streamed;

  // A lock-step episode in packed bits, with the ground truth and a listing.
  RecordSession(dir / "world_service" / "lockstep-packed", replies,
                [&](const auto&, Recorder& recorder, std::string& session) {
                  recorder.Send(Handshake(), session);
                  const uint64_t world =
                      WorldOf(recorder.Send(Create(v1::FRAME_ENCODING_PACKED_BITS), session));
                  first_frame = recorder.Send(Reset(world), session).observation().frame().data();
                  frames += first_frame;
                  for (int i = 0; i < 40; ++i) {
                    const v1::Response step = recorder.Send(Step(world, ActionAt(i)), session);
                    if (i < 24) frames += step.observation().frame().data();
                  }
                  recorder.Send(GroundTruth(world), session);
                  recorder.Send(List(), session);
                  recorder.Send(Close(world), session);
                });

  // One byte per pixel, then a batch of resets and steps of it (with an unknown world).
  RecordSession(dir / "world_service" / "bytes-and-batch", replies,
                [&](const auto&, Recorder& recorder, std::string& session) {
                  const uint64_t world =
                      WorldOf(recorder.Send(Create(v1::FRAME_ENCODING_BYTES), session));
                  recorder.Send(Reset(world), session);
                  for (int i = 0; i < 4; ++i) recorder.Send(Step(world, ActionAt(i)), session);
                  recorder.Send(Batch(world), session);
                  recorder.Send(Close(world), session);
                });

  // Batches of every item an Observation, over worlds of two encodings.
  RecordSession(dir / "world_service" / "row-runs-batch", replies,
                [&](const auto&, Recorder& recorder, std::string& session) {
                  const std::vector<uint64_t> worlds = {
                      WorldOf(recorder.Send(Create(v1::FRAME_ENCODING_ROW_RUNS), session)),
                      WorldOf(recorder.Send(Create(v1::FRAME_ENCODING_PACKED_BITS), session))};
                  recorder.Send(BatchOf(worlds, v1::ACTION_UNSPECIFIED), session);
                  recorder.Send(BatchOf(worlds, v1::ACTION_UP), session);
                  recorder.Send(BatchOf({worlds[0]}, v1::ACTION_DOWN), session);
                });

  // A ROW_DELTA world beside a packed one: numbered key frames and deltas by Step requests and
  // batch items (twice the same world in one batch), a full frame, a failed step, and a
  // real-time ROW_DELTA world refused.
  RecordSession(dir / "world_service" / "row-delta", replies,
                [&](const auto&, Recorder& recorder, std::string& session) {
                  const uint64_t delta =
                      WorldOf(recorder.Send(Create(v1::FRAME_ENCODING_ROW_DELTA), session));
                  const uint64_t packed =
                      WorldOf(recorder.Send(Create(v1::FRAME_ENCODING_PACKED_BITS), session));
                  recorder.Send(Reset(delta), session);
                  for (int i = 0; i < 6; ++i) recorder.Send(Step(delta, ActionAt(i)), session);
                  v1::Request full = Step(delta, v1::ACTION_DOWN);
                  full.mutable_step()->set_full_frame(true);
                  recorder.Send(full, session);
                  recorder.Send(Step(delta, v1::ACTION_UNSPECIFIED), session);
                  recorder.Send(BatchOf({packed, delta}, v1::ACTION_UNSPECIFIED), session);
                  recorder.Send(BatchOf({delta, packed, delta}, v1::ACTION_UP), session);
                  recorder.Send(Create(v1::FRAME_ENCODING_ROW_DELTA, 50), session);
                  recorder.Send(Close(delta), session);
                });

  // Errors: unknown world, a step before a reset, no action, a closed world, a bad config, a
  // wrong version, an empty request.
  RecordSession(
      dir / "world_service" / "errors", replies,
      [&](const auto&, Recorder& recorder, std::string& session) {
        recorder.Send(Step(99, v1::ACTION_UP), session);
        const uint64_t world =
            WorldOf(recorder.Send(Create(v1::FRAME_ENCODING_PACKED_BITS), session));
        recorder.Send(Step(world, v1::ACTION_UP), session);
        recorder.Send(Reset(world), session);
        recorder.Send(Step(world, v1::ACTION_UNSPECIFIED), session);
        recorder.Send(Close(world), session);
        recorder.Send(Reset(world), session);
        v1::Request bad = Create(v1::FRAME_ENCODING_PACKED_BITS);
        bad.mutable_create_world()->mutable_config()->set_wall_thickness(1u << 31);
        recorder.Send(bad, session);
        v1::Request version = Handshake();
        version.mutable_handshake()->set_protocol_version(v1::PROTOCOL_VERSION_UNSPECIFIED);
        recorder.Send(version, session);
        recorder.Send(v1::Request(), session);
      });

  // A real-time world, streamed to a subscriber.
  RecordSession(
      dir / "world_service" / "realtime", replies,
      [&](const pong::testing::ServerProcess& server, Recorder& recorder, std::string& session) {
        auto subscriber =
            pong::client::StreamSubscriber::Connect(server.stream_endpoint(), std::nullopt);
        if (!subscriber.ok()) Recorder::Fail(subscriber.status().message());
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        const uint64_t world =
            WorldOf(recorder.Send(Create(v1::FRAME_ENCODING_PACKED_BITS, 50), session));
        recorder.Send(Step(world, v1::ACTION_DOWN), session);
        streamed = subscriber->Next(5000);
        if (!streamed) Recorder::Fail("no streamed frame within 5 s");
        recorder.Send(List(), session);
        recorder.Send(Close(world), session);
      });

  for (const auto& [name, reply] : replies) {
    Write(dir / "client_reply" / name, std::string(1, '\0') + reply);
    Write(dir / "python_batch_reply" / name, reply);
  }
  Write(dir / "client_reply" / "stream_frame",
        std::string(1, '\1') + streamed->SerializeAsString());
  const std::string bare = {2, 48, 0, 40, 0, v1::FRAME_ENCODING_PACKED_BITS};
  Write(dir / "client_reply" / "bare-frame-packed", bare + first_frame);

  Write(dir / "perception" / "small-world", PerceptionHeader(48, 40, 0) + frames);
  Write(dir / "perception" / "small-world-4-connected", PerceptionHeader(48, 40, 1 | 2) + frames);
  std::printf("wrote the corpus to %s\n", dir.c_str());
  return 0;
}
