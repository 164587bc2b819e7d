// Fuzzes WorldService::HandleBytes, the server's whole request path without sockets: every
// request kind the proto has (batches and every frame encoding included) reaches it through
// the parser. An input is a session (records.h): each record is handed to one fresh service
// as a request, in order, on a clock that advances 20 ms per request, with real-time worlds
// ticked, idle worlds reaped and a subscriber on every stream topic, as the transport drives
// it. The limits are small so that a sequence of requests stays fast and reaches them.
//
// World ids are unguessable (server/world_ids.h), so the ids a recorded request sequence names
// cannot match the ones a fresh service hands out: a request that parses has each world id n in
// 1..(worlds created so far) replaced with the n-th id this input's service created, so
// requests reach open worlds; bytes that do not parse go to the service as they are.
//
// Besides "never crashes", every reply must hold what a client relies on: a result is set, the
// request's id is echoed when the request parses, the reply serializes, and every frame the
// service sends (replies, batch results, streamed frames) decodes in the C++ client at its
// stated size. A ROW_DELTA world's reply frames are numbered 1, 2, 3... in reply order, its key
// frames decode, its deltas apply to the frame numbered one less (the reference decoder of
// tests/server/row_delta_reference.h), and the frame so held is the one its stream carried last,
// a ROW_RUNS frame with no number.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <google/protobuf/stubs/logging.h>

#include "pong/client/frame_decoding.h"
#include "pong/common/check.h"
#include "pong/v1/pong.pb.h"
#include "server/world_service.h"
#include "tests/fuzz/records.h"
#include "tests/server/row_delta_reference.h"

namespace {

using pong::server::Clock;

void CheckFrameDecodes(const pong::v1::Frame& frame) {
  p2p::BitFrame decoded;
  P2P_CHECK(pong::client::DecodeFrame(frame, decoded).ok());
  P2P_CHECK(decoded.width() == static_cast<int>(frame.width()) &&
            decoded.height() == static_cast<int>(frame.height()));
}

// Serializes every streamed frame, checks that it decodes and keeps each world's last one.
class CheckingSink final : public pong::server::StreamSink {
 public:
  bool Wants(std::string_view topic) override {
    P2P_CHECK(topic.starts_with("world/"));
    return true;
  }
  void Publish(std::string_view topic, const pong::v1::StreamFrame& frame) override {
    P2P_CHECK(topic.starts_with("world/"));
    P2P_CHECK(frame.SerializeToString(&bytes_));
    const pong::v1::Frame& wire = frame.observation().frame();
    CheckFrameDecodes(wire);
    P2P_CHECK(wire.number() == 0 && wire.encoding() != pong::v1::FRAME_ENCODING_ROW_DELTA);
    P2P_CHECK(pong::client::DecodeFrame(wire, last_[frame.observation().world_id()]).ok());
  }
  // The last frame streamed of world `id` (an empty frame when none was).
  const p2p::BitFrame& Last(uint64_t id) { return last_[id]; }

 private:
  std::string bytes_;
  std::map<uint64_t, p2p::BitFrame> last_;
};

// What a client holds of each ROW_DELTA world: its last reply frame and that frame's number.
struct HeldFrame {
  uint64_t number = 0;
  p2p::BitFrame frame;
};
using HeldFrames = std::map<uint64_t, HeldFrame>;

// Checks a reply's frame of world `id` as a client takes it: on a ROW_DELTA world (a numbered
// frame) the next number, a key frame or a delta on the held frame; on any other a whole frame.
void CheckReplyFrame(uint64_t id, const pong::v1::Frame& wire, HeldFrames& held) {
  if (wire.number() == 0) {
    P2P_CHECK(wire.encoding() != pong::v1::FRAME_ENCODING_ROW_DELTA);
    CheckFrameDecodes(wire);
    return;
  }
  HeldFrame& h = held[id];
  P2P_CHECK(wire.number() == h.number + 1);
  h.number = wire.number();
  if (wire.encoding() == pong::v1::FRAME_ENCODING_ROW_RUNS) {
    P2P_CHECK(pong::client::DecodeFrame(wire, h.frame).ok());
    return;
  }
  P2P_CHECK(wire.encoding() == pong::v1::FRAME_ENCODING_ROW_DELTA);
  auto applied = pong::testing::ApplyRowDelta(h.frame, wire.data());
  P2P_CHECK_MSG(applied.ok(), applied.status().message().c_str());
  h.frame = std::move(applied).value();
}

void CheckReply(std::span<const uint8_t> request_bytes, const pong::v1::Response& response,
                std::string& scratch, HeldFrames& held, CheckingSink& sink) {
  P2P_CHECK(response.result_case() != pong::v1::Response::RESULT_NOT_SET);
  pong::v1::Request request;
  if (request.ParseFromArray(request_bytes.data(), static_cast<int>(request_bytes.size()))) {
    P2P_CHECK(response.request_id() == request.request_id());
  }
  P2P_CHECK(response.SerializeToString(&scratch));
  std::vector<uint64_t> numbered;  // the ROW_DELTA worlds whose frames the reply carries
  const auto check = [&](const pong::v1::Observation& o) {
    CheckReplyFrame(o.world_id(), o.frame(), held);
    if (o.frame().number() != 0) numbered.push_back(o.world_id());
  };
  if (response.has_observation()) check(response.observation());
  if (response.has_ground_truth()) CheckFrameDecodes(response.ground_truth().background());
  for (const pong::v1::BatchResult& result : response.batch().results()) {
    if (result.has_observation()) check(result.observation());
  }
  // Each of those worlds' frames was streamed as the reply was made: the last is the one held.
  for (const uint64_t id : numbered) P2P_CHECK(held[id].frame == sink.Last(id));
}

// Replaces world id n (1-based, as a fresh server with sequential ids would have named it) with
// the n-th id in `created`; other ids stay.
void MapWorldId(const std::vector<uint64_t>& created, uint64_t& id) {
  if (id >= 1 && id <= created.size()) id = created[id - 1];
}

// The request to hand the service: `bytes` with its world ids mapped (MapWorldId) when they
// parse as a Request naming worlds, `bytes` unchanged otherwise.
std::span<const uint8_t> MappedRequest(std::span<const uint8_t> bytes,
                                       const std::vector<uint64_t>& created,
                                       pong::v1::Request& request, std::string& out) {
  if (!request.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) return bytes;
  auto map = [&](auto* message) {
    uint64_t id = message->world_id();
    MapWorldId(created, id);
    message->set_world_id(id);
  };
  if (request.has_reset()) map(request.mutable_reset());
  if (request.has_step()) map(request.mutable_step());
  if (request.has_close_world()) map(request.mutable_close_world());
  if (request.has_get_ground_truth()) map(request.mutable_get_ground_truth());
  if (request.has_batch()) {  // (mutable_batch() would make any request a batch)
    for (auto& item : *request.mutable_batch()->mutable_items()) {
      if (item.has_reset()) map(item.mutable_reset());
      if (item.has_step()) map(item.mutable_step());
    }
  }
  if (!request.SerializeToString(&out)) return bytes;
  return std::span(reinterpret_cast<const uint8_t*>(out.data()), out.size());
}

pong::server::ServiceOptions FuzzOptions() {
  pong::server::ServiceOptions options;
  options.max_message_bytes = 4096;
  options.idle_timeout = std::chrono::seconds(2);
  options.max_worlds = 8;
  options.max_pipelined_requests = 16;
  options.max_frame_pixels = 128 * 128;
  options.max_world_memory_bytes = 256 * 1024;
  options.ground_truth = true;
  return options;
}

}  // namespace

// libprotobuf logs every string field that is not UTF-8 to stderr; the fuzzer makes many.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  CheckingSink sink;
  pong::server::WorldService service(FuzzOptions(), &sink);
  Clock::time_point now = Clock::time_point() + std::chrono::hours(1);
  pong::v1::Response response;
  std::string scratch;
  const pong::server::Caller caller{.client = "connection:fuzz"};
  std::vector<uint64_t> created;
  pong::v1::Request parsed;
  std::string mapped;
  HeldFrames held;
  pong::fuzz::RecordReader records(std::span(data, size));
  std::span<const uint8_t> record;
  while (records.Next(record)) {
    const std::span<const uint8_t> request = MappedRequest(record, created, parsed, mapped);
    service.HandleBytes(request.data(), request.size(), now, caller, response);
    CheckReply(request, response, scratch, held, sink);
    if (response.has_create_world()) created.push_back(response.create_world().spec().world_id());
    P2P_CHECK(service.open_worlds() <= service.options().max_worlds);
    now += std::chrono::milliseconds(20);
    service.Tick(now);
    service.ReapIdle(now);
  }
  return 0;
}
