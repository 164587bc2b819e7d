#include "client/conformance/conformance_suite.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <string_view>
#include <thread>
#include <utility>

#include <zmq.hpp>

#include "client/conformance/wire_connection.h"
#include "pong/common/bit_frame.h"
#include "pong/common/rng.h"
#include "pong/v1/pong.pb.h"

namespace pong::conformance {
namespace {

namespace v1 = pong::v1;

// A failed expectation; thrown by the helpers below and caught by the runner only.
struct CheckFailure {
  std::string what;
};
// The check does not apply to this server.
struct CheckSkipped {
  std::string why;
};

void Expect(bool condition, std::string_view what) {
  if (!condition) throw CheckFailure{std::string(what)};
}

// The defaults (docs/world.md, "Configuration") a server must apply to an empty WorldConfig.
constexpr int kWidth = 300;
constexpr int kHeight = 200;
constexpr int kWall = 2;
constexpr int kPaddleWidth = 4;
constexpr int kPaddleHeight = 30;
constexpr int kLeftPaddleX = 10;
constexpr int kRightPaddleX = 286;
constexpr int kPuckSize = 4;
constexpr int kMaxSteps = 1000;
constexpr size_t kPackedBytes = 7500;
// Where a reset puts the objects: everything centred.
constexpr int kStartPaddleY = (kHeight - kPaddleHeight) / 2;  // 85
constexpr int kStartPuckX = (kWidth - kPuckSize) / 2;         // 148
constexpr int kStartPuckY = (kHeight - kPuckSize) / 2;        // 98

// Everything a check needs: the options, a ZeroMQ context and the main connection.
class Session {
 public:
  explicit Session(const ConformanceOptions& options)
      : options_(options),
        main_(context_, options.endpoint, zmq::socket_type::dealer, options.timeout_ms,
              options.curve) {}

  const ConformanceOptions& options() const { return options_; }
  zmq::context_t& context() { return context_; }
  WireConnection& main() { return main_; }
  WireConnection Connect(zmq::socket_type type = zmq::socket_type::dealer) {
    return WireConnection(context_, options_.endpoint, type, options_.timeout_ms, options_.curve);
  }
  // The handshake reply, fetched once by the first check.
  v1::HandshakeReply hello;

  bool HasCapability(std::string_view name) const {
    return std::find(hello.capabilities().begin(), hello.capabilities().end(), name) !=
           hello.capabilities().end();
  }

 private:
  ConformanceOptions options_;
  zmq::context_t context_;
  WireConnection main_;
};

std::string_view ResultName(const v1::Response& r) {
  if (r.result_case() == v1::Response::RESULT_NOT_SET) return "nothing";
  return v1::Response::GetDescriptor()->FindFieldByNumber(r.result_case())->name();
}

// Sends `request` and returns the reply, which must echo the id and hold `expected`.
v1::Response CallOk(WireConnection& c, v1::Request& request, v1::Response::ResultCase expected) {
  const auto reply = c.Call(request);
  Expect(reply.has_value(), fmt::format("no reply within the timeout from {}", c.endpoint()));
  if (reply->has_error()) {
    throw CheckFailure{fmt::format("error reply {}: {}", v1::ErrorCode_Name(reply->error().code()),
                                   reply->error().message())};
  }
  Expect(reply->request_id() == request.request_id(),
         fmt::format("reply echoes request_id {}, sent {}", reply->request_id(),
                     request.request_id()));
  Expect(reply->result_case() == expected, fmt::format("reply holds {}", ResultName(*reply)));
  return *reply;
}

// Expects an error reply with `code` and a non-empty message; `echo` = the id must be echoed.
void ExpectError(const std::optional<v1::Response>& reply, v1::ErrorCode code,
                 std::optional<uint64_t> echo) {
  Expect(reply.has_value(), "no reply within the timeout");
  Expect(reply->has_error(),
         fmt::format("expected error {}, got {}", v1::ErrorCode_Name(code), ResultName(*reply)));
  Expect(reply->error().code() == code,
         fmt::format("expected {}, got {} ({})", v1::ErrorCode_Name(code),
                     v1::ErrorCode_Name(reply->error().code()), reply->error().message()));
  Expect(!reply->error().message().empty(), "the error has no message for a person");
  if (echo) {
    Expect(reply->request_id() == *echo,
           fmt::format("error reply has request_id {}, sent {}", reply->request_id(), *echo));
  }
}

void CallError(WireConnection& c, v1::Request& request, v1::ErrorCode code) {
  const auto reply = c.Call(request);
  ExpectError(reply, code, request.request_id());
}

v1::Request Handshake(v1::ProtocolVersion version = v1::PROTOCOL_VERSION_1) {
  v1::Request r;
  r.mutable_handshake()->set_protocol_version(version);
  r.mutable_handshake()->set_client_name("pong-conformance");
  return r;
}

v1::Request Create(const v1::WorldConfig& config, uint64_t seed,
                   v1::FrameEncoding encoding = v1::FRAME_ENCODING_PACKED_BITS,
                   double tick_rate_hz = 0) {
  v1::Request r;
  auto* c = r.mutable_create_world();
  *c->mutable_config() = config;
  c->set_seed(seed);
  c->set_encoding(encoding);
  c->set_tick_rate_hz(tick_rate_hz);
  return r;
}

v1::Request ResetRequest(uint64_t world, std::optional<uint64_t> seed = std::nullopt) {
  v1::Request r;
  r.mutable_reset()->set_world_id(world);
  if (seed) r.mutable_reset()->set_seed(*seed);
  return r;
}

// A Step; `action` may be any int (unknown enum values are sent as is, via reflection).
v1::Request StepRequest(uint64_t world, int action) {
  v1::Request r;
  auto* step = r.mutable_step();
  step->set_world_id(world);
  v1::Step::GetReflection()->SetEnumValue(
      step, v1::Step::GetDescriptor()->FindFieldByName("action"), action);
  return r;
}

v1::Request CloseRequest(uint64_t world) {
  v1::Request r;
  r.mutable_close_world()->set_world_id(world);
  return r;
}

v1::WorldSpec CreateWorld(Session& s, const v1::WorldConfig& config, uint64_t seed,
                          v1::FrameEncoding encoding = v1::FRAME_ENCODING_PACKED_BITS,
                          double tick_rate_hz = 0) {
  auto request = Create(config, seed, encoding, tick_rate_hz);
  return CallOk(s.main(), request, v1::Response::kCreateWorld).create_world().spec();
}

v1::Observation Reset(Session& s, uint64_t world, std::optional<uint64_t> seed = std::nullopt) {
  auto request = ResetRequest(world, seed);
  return CallOk(s.main(), request, v1::Response::kObservation).observation();
}

v1::Observation Step(Session& s, uint64_t world, v1::Action action) {
  auto request = StepRequest(world, action);
  return CallOk(s.main(), request, v1::Response::kObservation).observation();
}

void CloseWorld(Session& s, uint64_t world) {
  auto request = CloseRequest(world);
  CallOk(s.main(), request, v1::Response::kCloseWorld);
}

// Closes the world when the check is done, whatever its outcome.
class WorldGuard {
 public:
  WorldGuard(Session& s, uint64_t world) : s_(s), world_(world) {}
  ~WorldGuard() {
    // Best effort: a close that fails (ZeroMQ throws on a broken socket) must not end the run
    // from a destructor; the check's own outcome is already decided.
    try {
      auto request = CloseRequest(world_);
      s_.main().Call(request);
    } catch (const std::exception&) {
    }
  }
  WorldGuard(const WorldGuard&) = delete;
  WorldGuard& operator=(const WorldGuard&) = delete;

 private:
  Session& s_;
  uint64_t world_;
};

// The protobuf varint at data[at], advancing `at`; at most 5 bytes (the ROW_RUNS format).
uint64_t RowRunsVarint(const std::string& data, size_t& at) {
  uint64_t value = 0;
  for (int i = 0; i < 5; ++i) {
    Expect(at < data.size(), fmt::format("ROW_RUNS data ends inside a varint at byte {}", at));
    const auto byte = static_cast<uint8_t>(data[at++]);
    value |= static_cast<uint64_t>(byte & 0x7f) << (7 * i);
    if ((byte & 0x80) == 0) return value;
  }
  throw CheckFailure{fmt::format("ROW_RUNS varint longer than 5 bytes before byte {}", at)};
}

// Draws row `y` of `encoding`'s (ROW_RUNS or ROW_DELTA) `data` at `at` into `out`, which holds
// nothing on that row yet, checking every rule of a row: its run count, then maximal runs within
// the width.
void DrawRow(const std::string& data, size_t& at, const char* encoding, int y, p2p::BitFrame& out) {
  const uint64_t runs = RowRunsVarint(data, at);
  uint64_t x = 0;
  for (uint64_t r = 0; r < runs; ++r) {
    const uint64_t skip = RowRunsVarint(data, at);
    const uint64_t length = RowRunsVarint(data, at);
    Expect(length > 0, fmt::format("{} row {} run {} has length 0", encoding, y, r));
    Expect(r == 0 || skip > 0,
           fmt::format("{} row {} run {} has skip 0: runs are not maximal", encoding, y, r));
    x += skip;
    Expect(x + length <= static_cast<uint64_t>(out.width()),
           fmt::format("{} row {} run {} ends at {}, past the width", encoding, y, r, x + length));
    out.SetRowSpan(y, static_cast<int>(x), static_cast<int>(x + length) - 1);
    x += length;
  }
}

// A ROW_RUNS frame (proto/pong/v1/pong.proto) drawn into `out`, checking every rule of the
// format.
p2p::BitFrame DecodeRowRuns(const v1::Frame& frame, p2p::BitFrame& out) {
  const std::string& data = frame.data();
  size_t at = 0;
  for (int y = 0; y < out.height(); ++y) DrawRow(data, at, "ROW_RUNS", y, out);
  Expect(at == data.size(),
         fmt::format("ROW_RUNS data has {} bytes after the last row", data.size() - at));
  return out;
}

// The frame as a BitFrame (PACKED_BITS, BYTES or ROW_RUNS), checking its size.
p2p::BitFrame Decode(const v1::Frame& frame) {
  const int w = static_cast<int>(frame.width());
  const int h = static_cast<int>(frame.height());
  Expect(w > 0 && h > 0, fmt::format("frame is {} x {}", w, h));
  p2p::BitFrame out(w, h);
  const std::string& data = frame.data();
  if (frame.encoding() == v1::FRAME_ENCODING_BYTES) {
    Expect(data.size() == static_cast<size_t>(w) * h,
           fmt::format("BYTES frame has {} bytes, expected {}", data.size(), w * h));
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) out.Set(x, y, data[static_cast<size_t>(y) * w + x] != 0);
    }
    return out;
  }
  if (frame.encoding() == v1::FRAME_ENCODING_ROW_RUNS) return DecodeRowRuns(frame, out);
  Expect(frame.encoding() == v1::FRAME_ENCODING_PACKED_BITS,
         fmt::format("frame encoding {}", static_cast<int>(frame.encoding())));
  Expect(data.size() == p2p::PackedSize(w, h),
         fmt::format("PACKED_BITS frame has {} bytes, expected {}", data.size(),
                     p2p::PackedSize(w, h)));
  out.Assign(w, h, {reinterpret_cast<const uint8_t*>(data.data()), data.size()});
  return out;
}

void FillRect(p2p::BitFrame& f, int x, int y, int w, int h) {
  for (int row = y; row < y + h; ++row) f.SetRowSpan(row, x, x + w - 1);
}

// The default world's frame with the paddles' top row at `paddle_y` and the puck's rounded
// top-left corner at (puck_x, puck_y).
p2p::BitFrame ExpectedFrame(int paddle_y, int puck_x, int puck_y) {
  p2p::BitFrame f(kWidth, kHeight);
  FillRect(f, 0, 0, kWidth, kWall);
  FillRect(f, 0, kHeight - kWall, kWidth, kWall);
  FillRect(f, kLeftPaddleX, paddle_y, kPaddleWidth, kPaddleHeight);
  FillRect(f, kRightPaddleX, paddle_y, kPaddleWidth, kPaddleHeight);
  FillRect(f, puck_x, puck_y, kPuckSize, kPuckSize);
  return f;
}

// The top row of the paddle drawn in column x (below the top wall), or -1.
int PaddleTop(const p2p::BitFrame& f, int x) {
  for (int y = kWall; y < f.height() - kWall; ++y) {
    if (f.Get(x, y)) return y;
  }
  return -1;
}

// The leftmost column with an on-pixel between the paddles (the puck's left edge), or -1.
int PuckLeft(const p2p::BitFrame& f) {
  for (int x = kLeftPaddleX + kPaddleWidth; x < kRightPaddleX; ++x) {
    for (int y = kWall; y < f.height() - kWall; ++y) {
      if (f.Get(x, y)) return x;
    }
  }
  return -1;
}

// An observation's content, for comparing two runs.
std::string Fingerprint(const v1::Observation& o) {
  return fmt::format("{}|{}|{}|{}|{}|{}", o.frame().data(), o.reward(), o.terminated(),
                     o.truncated(), o.episode(), o.step());
}

// Plays `steps` seeded-random actions on `world` from a reset, resetting whenever an episode
// ends; returns the fingerprints of every observation.
std::vector<std::string> Play(Session& s, uint64_t world, uint64_t action_seed, int steps,
                              std::optional<uint64_t> reset_seed = std::nullopt) {
  p2p::Rng rng(action_seed);
  std::vector<std::string> out;
  auto obs = Reset(s, world, reset_seed);
  out.push_back(Fingerprint(obs));
  for (int i = 0; i < steps; ++i) {
    obs = Step(s, world, static_cast<v1::Action>(1 + rng.UniformInt(3)));
    out.push_back(Fingerprint(obs));
    if (obs.terminated() || obs.truncated()) {
      obs = Reset(s, world);
      out.push_back(Fingerprint(obs));
    }
  }
  return out;
}

// --- the checks ------------------------------------------------------------------------------

void HandshakeVersion1(Session& s) {
  auto request = Handshake();
  s.hello = CallOk(s.main(), request, v1::Response::kHandshake).handshake();
  Expect(s.hello.protocol_version() == v1::PROTOCOL_VERSION_1,
         fmt::format("server states version {}", static_cast<int>(s.hello.protocol_version())));
  const auto& encodings = s.hello.encodings();
  Expect(std::find(encodings.begin(), encodings.end(), v1::FRAME_ENCODING_PACKED_BITS) !=
             encodings.end(),
         "PACKED_BITS (the default encoding) is not listed in encodings");
  Expect(s.hello.max_message_bytes() > 0, "max_message_bytes is 0");
  Expect(s.HasCapability("lockstep"), "capability \"lockstep\" (the default clock) not listed");
}

void HandshakeAdvertisesLimits(Session& s) {
  const auto& h = s.hello;
  Expect(h.max_pipelined_requests() > 0, "max_pipelined_requests is 0");
  Expect(h.max_queued_bytes() > 0, "max_queued_bytes is 0");
  // The default 300 x 200 world must fit both the frame limit and the memory budget.
  Expect(h.max_frame_pixels() >= uint64_t{300} * 200,
         fmt::format("max_frame_pixels {} is below the default 300 x 200 frame",
                     h.max_frame_pixels()));
  Expect(h.max_world_memory_bytes() >= uint64_t{300} * 200,
         fmt::format("max_world_memory_bytes {} cannot hold one default world",
                     h.max_world_memory_bytes()));
}

void HandshakeVersionMismatch(Session& s) {
  auto request = Handshake(static_cast<v1::ProtocolVersion>(2));
  CallError(s.main(), request, v1::ERROR_CODE_VERSION_MISMATCH);
}

void HandshakeFromReqSocket(Session& s) {
  auto req = s.Connect(zmq::socket_type::req);
  auto request = Handshake();
  CallOk(req, request, v1::Response::kHandshake);
  auto list = v1::Request();
  list.mutable_list_worlds();
  CallOk(req, list, v1::Response::kListWorlds);
}

void CreateWithDefaults(Session& s) {
  const auto spec = CreateWorld(s, {}, 1);
  WorldGuard guard(s, spec.world_id());
  Expect(spec.width() == kWidth && spec.height() == kHeight,
         fmt::format("frame {} x {}, expected 300 x 200", spec.width(), spec.height()));
  Expect(spec.encoding() == v1::FRAME_ENCODING_PACKED_BITS, "encoding is not PACKED_BITS");
  Expect(spec.actions_size() == 3 && spec.actions(0) == v1::ACTION_UP &&
             spec.actions(1) == v1::ACTION_DOWN && spec.actions(2) == v1::ACTION_STEADY,
         "actions are not [UP, DOWN, STEADY]");
  Expect(spec.reward_min() == -1 && spec.reward_max() == 1,
         fmt::format("reward range [{}, {}]", spec.reward_min(), spec.reward_max()));
  Expect(spec.max_steps() == kMaxSteps, fmt::format("max_steps {}", spec.max_steps()));
  Expect(spec.tick_rate_hz() == 0, "a world created without tick_rate_hz is not lock-step");
  Expect(spec.stream_topic() == fmt::format("world/{}/", spec.world_id()),
         fmt::format("stream_topic \"{}\"", spec.stream_topic()));
  const auto& c = spec.config();
  const auto* reflection = v1::WorldConfig::GetReflection();
  const auto* descriptor = v1::WorldConfig::GetDescriptor();
  for (int i = 0; i < descriptor->field_count(); ++i) {
    if (descriptor->field(i)->is_repeated()) continue;  // changes: none by default
    Expect(reflection->HasField(c, descriptor->field(i)),
           fmt::format("effective config leaves {} unset", descriptor->field(i)->name()));
  }
  Expect(c.width() == 300 && c.height() == 200 && c.wall_thickness() == 2 &&
             c.paddle_width() == 4 && c.paddle_height() == 30 && c.paddle_margin() == 10 &&
             c.paddle_speed() == 2 && c.puck_size() == 4 && c.puck_speed_x() == 3.0 &&
             c.puck_vy_max() == 0.5 && !c.random_x_direction() && c.english() == 0 &&
             c.pixel_noise() == 0 && c.max_steps() == 1000 && c.changes_size() == 0 &&
             c.centre_band() == 0,
         fmt::format("effective config differs from the pong.v1 defaults (docs/world.md): {}",
                     c.ShortDebugString()));
}

void CreateWithOverrides(Session& s) {
  v1::WorldConfig config;
  config.set_max_steps(50);
  config.set_paddle_height(40);
  const auto spec = CreateWorld(s, config, 1);
  WorldGuard guard(s, spec.world_id());
  Expect(spec.max_steps() == 50 && spec.config().max_steps() == 50, "max_steps override lost");
  Expect(spec.config().paddle_height() == 40, "paddle_height override lost");
  Expect(spec.config().width() == 300 && spec.config().paddle_width() == 4,
         "fields not overridden lost their defaults");
  const auto first = Decode(Reset(s, spec.world_id()).frame());
  const int top = PaddleTop(first, kLeftPaddleX);
  Expect(top == (kHeight - 40) / 2 && first.Get(kLeftPaddleX, top + 39) &&
             !first.Get(kLeftPaddleX, top + 40),
         "the first frame does not show a centred 40 px paddle");
}

void CreateRejectsBadConfig(Session& s) {
  v1::WorldConfig too_tall;
  too_tall.set_paddle_height(500);
  auto request = Create(too_tall, 1);
  CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
  v1::WorldConfig empty;
  empty.set_width(0);
  request = Create(empty, 1);
  CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
  v1::WorldConfig noisy;
  noisy.set_pixel_noise(1.5);
  request = Create(noisy, 1);
  CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
}

void RequireScheduledChanges(const Session& s) {
  if (!s.HasCapability("scheduled_changes")) {
    throw CheckSkipped{"server does not offer \"scheduled_changes\""};
  }
}

// A second puck, an obstacle and 40-row paddles, all at episode 2: episode 1 is the default
// world's, episode 2 starts with all three, and the effective config echoes them.
void CreateWithScheduledChanges(Session& s) {
  RequireScheduledChanges(s);
  v1::WorldConfig config;
  auto* puck = config.add_changes();
  puck->set_episode(2);
  puck->mutable_second_puck();
  auto* block = config.add_changes();
  block->set_episode(2);
  block->mutable_obstacle()->set_x(200);
  block->mutable_obstacle()->set_y(40);
  block->mutable_obstacle()->set_width(10);
  block->mutable_obstacle()->set_height(30);
  auto* paddles = config.add_changes();
  paddles->set_episode(2);
  paddles->set_paddle_height(40);
  const auto spec = CreateWorld(s, config, 3);
  WorldGuard guard(s, spec.world_id());
  Expect(spec.config().changes_size() == 3 && spec.config().changes(1).obstacle().x() == 200 &&
             spec.config().changes(2).paddle_height() == 40,
         fmt::format("effective config lost the changes: {}", spec.config().ShortDebugString()));
  Expect(spec.reward_max() == 2, "a world with two pucks does not say reward_max 2");
  const auto first = Decode(Reset(s, spec.world_id()).frame());
  Expect(first == ExpectedFrame(kStartPaddleY, kStartPuckX, kStartPuckY),
         "episode 1 is not the default world's first frame");
  auto second = Reset(s, spec.world_id());
  Expect(second.episode() == 2, "a second reset is not episode 2");
  p2p::BitFrame expected(kWidth, kHeight);
  FillRect(expected, 0, 0, kWidth, kWall);
  FillRect(expected, 0, kHeight - kWall, kWidth, kWall);
  FillRect(expected, kLeftPaddleX, (kHeight - 40) / 2, kPaddleWidth, 40);
  FillRect(expected, kRightPaddleX, (kHeight - 40) / 2, kPaddleWidth, 40);
  FillRect(expected, kStartPuckX, kStartPuckY, kPuckSize, kPuckSize);  // both pucks
  FillRect(expected, 200, 40, 10, 30);
  Expect(Decode(second.frame()) == expected,
         "episode 2's first frame is not walls + 40-row paddles + puck + obstacle");
  // Launched in opposite directions, the two pucks are two blobs after a few steps.
  for (int i = 0; i < 3; ++i) second = Step(s, spec.world_id(), v1::ACTION_STEADY);
  const auto frame = Decode(second.frame());
  int puck_columns = 0;
  for (int x = kLeftPaddleX + kPaddleWidth; x < kRightPaddleX; ++x) {
    if (x >= 200 && x < 210) continue;
    bool on = false;
    for (int y = kWall; y < kHeight - kWall; ++y) on = on || frame.Get(x, y);
    puck_columns += on;
  }
  Expect(puck_columns == 2 * kPuckSize,
         fmt::format("{} columns hold a puck after 3 steps, expected 2 pucks of {}", puck_columns,
                     kPuckSize));
}

void CreateRejectsBadChanges(Session& s) {
  RequireScheduledChanges(s);
  v1::WorldConfig none;
  none.add_changes()->set_episode(1);
  auto request = Create(none, 1);
  CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
  v1::WorldConfig on_puck;
  auto* block = on_puck.add_changes();
  block->set_episode(1);
  block->mutable_obstacle()->set_x(140);
  block->mutable_obstacle()->set_y(90);
  block->mutable_obstacle()->set_width(20);
  block->mutable_obstacle()->set_height(20);
  request = Create(on_puck, 1);
  CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
  v1::WorldConfig episode_zero;
  episode_zero.add_changes()->mutable_second_puck();
  request = Create(episode_zero, 1);
  CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
}

void CreateRejectsUnknownEncoding(Session& s) {
  auto request = Create({}, 1, static_cast<v1::FrameEncoding>(77));
  CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
}

void ResetGivesTheFirstFrame(Session& s) {
  const auto spec = CreateWorld(s, {}, 7);
  WorldGuard guard(s, spec.world_id());
  const auto obs = Reset(s, spec.world_id());
  Expect(obs.world_id() == spec.world_id(), "observation names another world");
  Expect(obs.frame().width() == kWidth && obs.frame().height() == kHeight, "frame size");
  Expect(obs.frame().data().size() == kPackedBytes,
         fmt::format("packed frame has {} bytes, expected 7500", obs.frame().data().size()));
  Expect(obs.reward() == 0 && !obs.terminated() && !obs.truncated(), "reset outcome not neutral");
  Expect(obs.episode() == 1 && obs.step() == 0,
         fmt::format("episode {} step {}, expected 1 and 0", obs.episode(), obs.step()));
  const auto frame = Decode(obs.frame());
  const auto expected = ExpectedFrame(kStartPaddleY, kStartPuckX, kStartPuckY);
  Expect(frame == expected,
         fmt::format("first frame is not walls + centred paddles + centred puck ({} on-pixels, "
                     "expected {})",
                     frame.CountOn(), expected.CountOn()));
  Expect(Reset(s, spec.world_id()).episode() == 2, "a second reset is not episode 2");
}

void StepMovesPaddlesAndPuck(Session& s) {
  const auto spec = CreateWorld(s, {}, 11);
  WorldGuard guard(s, spec.world_id());
  const auto world = spec.world_id();
  Reset(s, world);
  const int start = kStartPaddleY;
  const std::pair<v1::Action, int> script[] = {{v1::ACTION_UP, start - 2},
                                               {v1::ACTION_DOWN, start},
                                               {v1::ACTION_DOWN, start + 2},
                                               {v1::ACTION_STEADY, start + 2}};
  uint32_t step = 0;
  for (const auto& [action, expected_top] : script) {
    const auto obs = Step(s, world, action);
    ++step;
    Expect(obs.step() == step && obs.episode() == 1,
           fmt::format("step counter {} after {} steps", obs.step(), step));
    Expect(obs.reward() == 0 && !obs.terminated() && !obs.truncated(), "early step not neutral");
    const auto frame = Decode(obs.frame());
    Expect(PaddleTop(frame, kLeftPaddleX) == expected_top &&
               PaddleTop(frame, kRightPaddleX) == expected_top,
           fmt::format("after {} the paddles' top rows are {} and {}, expected {}",
                       v1::Action_Name(action), PaddleTop(frame, kLeftPaddleX),
                       PaddleTop(frame, kRightPaddleX), expected_top));
    const int puck_x = kStartPuckX + 3 * static_cast<int>(step);
    Expect(PuckLeft(frame) == puck_x,
           fmt::format("puck's left column {}, expected {} (vx = +3)", PuckLeft(frame), puck_x));
  }
}

void PaddlesStopAtWalls(Session& s) {
  const auto spec = CreateWorld(s, {}, 12);
  WorldGuard guard(s, spec.world_id());
  for (const auto& [action, expected] :
       {std::pair{v1::ACTION_UP, kWall},
        std::pair{v1::ACTION_DOWN, kHeight - kWall - kPaddleHeight}}) {
    Reset(s, spec.world_id());
    v1::Observation obs;
    for (int i = 0; i < 45; ++i) obs = Step(s, spec.world_id(), action);
    Expect(!obs.terminated(), "episode ended before the paddles reached a wall");
    const int top = PaddleTop(Decode(obs.frame()), kLeftPaddleX);
    Expect(top == expected, fmt::format("after 45 x {} the paddle's top row is {}, expected {}",
                                        v1::Action_Name(action), top, expected));
  }
}

void MissGivesMinusOneAndTerminates(Session& s) {
  const auto spec = CreateWorld(s, {}, 13);
  WorldGuard guard(s, spec.world_id());
  Reset(s, spec.world_id());
  v1::Observation obs;
  int steps = 0;
  do {
    obs = Step(s, spec.world_id(), v1::ACTION_UP);
    ++steps;
    Expect(obs.reward() <= 0, "a hit with the paddles parked at the top");
  } while (!obs.terminated() && !obs.truncated() && steps < 200);
  Expect(obs.terminated() && !obs.truncated(), "the puck never left past the parked paddles");
  Expect(obs.reward() == -1, fmt::format("the miss rewarded {}, expected -1", obs.reward()));
  auto again = StepRequest(spec.world_id(), v1::ACTION_UP);
  CallError(s.main(), again, v1::ERROR_CODE_FAILED_PRECONDITION);
  Expect(Reset(s, spec.world_id()).step() == 0, "reset after a terminated episode");
}

void HitGivesPlusOne(Session& s) {
  v1::WorldConfig straight;  // the puck flies (almost) level into the centred paddles
  straight.set_puck_vy_max(0.001);
  const auto spec = CreateWorld(s, straight, 14);
  WorldGuard guard(s, spec.world_id());
  Reset(s, spec.world_id());
  int hits = 0;
  int previous_left = -1;
  bool reversed = false;
  for (int i = 0; i < 200; ++i) {
    const auto obs = Step(s, spec.world_id(), v1::ACTION_STEADY);
    Expect(!obs.terminated(), "the puck got past paddles it flies straight into");
    Expect(obs.reward() == 0 || obs.reward() == 1, fmt::format("reward {}", obs.reward()));
    hits += obs.reward() == 1;
    const int left = PuckLeft(Decode(obs.frame()));
    if (hits > 0 && previous_left >= 0 && left >= 0 && left < previous_left) reversed = true;
    previous_left = left;
  }
  Expect(hits >= 2, fmt::format("{} hits in 200 steps of a level puck, expected >= 2", hits));
  Expect(reversed, "the puck did not turn back after a hit");
}

// With centre_band 0.5 a level puck meets the centred paddles at their centre: every hit
// returns the puck but scores 0. A server that does not know the field (its WorldSpec leaves
// it unset) is skipped.
void CentreBandHitsScoreNothing(Session& s) {
  v1::WorldConfig band;
  band.set_puck_vy_max(0.001);
  band.set_centre_band(0.5);
  const auto spec = CreateWorld(s, band, 14);
  WorldGuard guard(s, spec.world_id());
  if (!spec.config().has_centre_band()) {
    throw CheckSkipped{"server does not echo centre_band (docs/world.md, The centre band)"};
  }
  Expect(spec.config().centre_band() == 0.5,
         fmt::format("effective centre_band {}", spec.config().centre_band()));
  Reset(s, spec.world_id());
  int previous_left = -1;
  int reversals = 0;
  for (int i = 0; i < 200; ++i) {
    const auto obs = Step(s, spec.world_id(), v1::ACTION_STEADY);
    Expect(!obs.terminated(), "the puck got past paddles it flies straight into");
    Expect(obs.reward() == 0, fmt::format("reward {} for a hit at the paddle's centre with "
                                          "centre_band 0.5",
                                          obs.reward()));
    const int left = PuckLeft(Decode(obs.frame()));
    if (previous_left >= 0 && left >= 0 && (left < previous_left) != (reversals % 2 == 1)) {
      ++reversals;
    }
    previous_left = left;
  }
  Expect(reversals >= 2,
         fmt::format("the puck turned back {} times in 200 steps, expected >= 2", reversals));
  v1::WorldConfig bad;
  bad.set_centre_band(1.5);
  auto request = Create(bad, 1);
  CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
}

void TruncatesAtTheStepCap(Session& s) {
  v1::WorldConfig config;
  config.set_max_steps(20);
  const auto spec = CreateWorld(s, config, 15);
  WorldGuard guard(s, spec.world_id());
  Reset(s, spec.world_id());
  for (int i = 1; i <= 20; ++i) {
    const auto obs = Step(s, spec.world_id(), v1::ACTION_STEADY);
    Expect(!obs.terminated(), "terminated during a short episode");
    Expect(obs.truncated() == (i == 20),
           fmt::format("truncated = {} at step {} of 20", obs.truncated(), i));
  }
  auto again = StepRequest(spec.world_id(), v1::ACTION_STEADY);
  CallError(s.main(), again, v1::ERROR_CODE_FAILED_PRECONDITION);
}

void StepBeforeReset(Session& s) {
  const auto spec = CreateWorld(s, {}, 16);
  WorldGuard guard(s, spec.world_id());
  auto request = StepRequest(spec.world_id(), v1::ACTION_UP);
  CallError(s.main(), request, v1::ERROR_CODE_FAILED_PRECONDITION);
}

void StepRejectsBadActions(Session& s) {
  const auto spec = CreateWorld(s, {}, 17);
  WorldGuard guard(s, spec.world_id());
  Reset(s, spec.world_id());
  for (int action : {static_cast<int>(v1::ACTION_UNSPECIFIED), 4, 99, -1}) {
    auto request = StepRequest(spec.world_id(), action);
    const auto reply = s.main().Call(request);
    try {
      ExpectError(reply, v1::ERROR_CODE_INVALID_ARGUMENT, request.request_id());
    } catch (const CheckFailure& failure) {
      throw CheckFailure{fmt::format("action {}: {}", action, failure.what)};
    }
  }
  Expect(Step(s, spec.world_id(), v1::ACTION_UP).step() == 1,
         "rejected actions advanced the world");
}

void UnknownWorld(Session& s) {
  const uint64_t unknown = 0xfeedface12345ULL;
  auto step = StepRequest(unknown, v1::ACTION_UP);
  CallError(s.main(), step, v1::ERROR_CODE_NOT_FOUND);
  auto reset = ResetRequest(unknown);
  CallError(s.main(), reset, v1::ERROR_CODE_NOT_FOUND);
  auto close = CloseRequest(unknown);
  CallError(s.main(), close, v1::ERROR_CODE_NOT_FOUND);
}

void SameSeedSameRun(Session& s) {
  const auto a = CreateWorld(s, {}, 1234);
  WorldGuard guard_a(s, a.world_id());
  const auto b = CreateWorld(s, {}, 1234);
  WorldGuard guard_b(s, b.world_id());
  const auto run_a = Play(s, a.world_id(), 99, 300);
  const auto run_b = Play(s, b.world_id(), 99, 300);
  Expect(run_a == run_b, "two worlds with the same seed and actions diverged");
}

void ResetSeedReseeds(Session& s) {
  const auto fresh = CreateWorld(s, {}, 77);
  WorldGuard guard_fresh(s, fresh.world_id());
  const auto other = CreateWorld(s, {}, 5);
  WorldGuard guard_other(s, other.world_id());
  const auto expected = Play(s, fresh.world_id(), 3, 200);
  // Episode counters differ (the other world has had an extra reset): compare frames only.
  Reset(s, other.world_id());
  auto reseeded = Play(s, other.world_id(), 3, 200, 77);
  auto frames = [](std::vector<std::string> run) {
    for (auto& f : run) f = f.substr(0, f.rfind('|', f.rfind('|') - 1));
    return run;
  };
  Expect(frames(reseeded) == frames(expected),
         "reset(seed) did not replay a fresh world of that seed");
}

void DifferentSeedsDiffer(Session& s) {
  const auto a = CreateWorld(s, {}, 1);
  WorldGuard guard_a(s, a.world_id());
  const auto b = CreateWorld(s, {}, 2);
  WorldGuard guard_b(s, b.world_id());
  Expect(Play(s, a.world_id(), 4, 300) != Play(s, b.world_id(), 4, 300),
         "seeds 1 and 2 played identically for 300 steps");
}

void BytesEncoding(Session& s) {
  const auto& e = s.hello.encodings();
  if (std::find(e.begin(), e.end(), v1::FRAME_ENCODING_BYTES) == e.end()) {
    throw CheckSkipped{"server does not offer FRAME_ENCODING_BYTES"};
  }
  const auto packed = CreateWorld(s, {}, 21);
  WorldGuard guard_packed(s, packed.world_id());
  const auto bytes = CreateWorld(s, {}, 21, v1::FRAME_ENCODING_BYTES);
  WorldGuard guard_bytes(s, bytes.world_id());
  Expect(bytes.encoding() == v1::FRAME_ENCODING_BYTES, "spec does not state BYTES");
  auto a = Reset(s, packed.world_id());
  auto b = Reset(s, bytes.world_id());
  for (int i = 0; i < 30; ++i) {
    Expect(b.frame().encoding() == v1::FRAME_ENCODING_BYTES, "frame not BYTES-encoded");
    Expect(Decode(a.frame()) == Decode(b.frame()), fmt::format("frames differ at step {}", i));
    const auto action = static_cast<v1::Action>(1 + i % 3);
    a = Step(s, packed.world_id(), action);
    b = Step(s, bytes.world_id(), action);
  }
}

void CloseWorldForgetsIt(Session& s) {
  const auto spec = CreateWorld(s, {}, 22);
  auto close = CloseRequest(spec.world_id());
  const auto reply = CallOk(s.main(), close, v1::Response::kCloseWorld);
  Expect(reply.close_world().world_id() == spec.world_id(), "close reply names another world");
  auto step = StepRequest(spec.world_id(), v1::ACTION_UP);
  CallError(s.main(), step, v1::ERROR_CODE_NOT_FOUND);
  auto again = CloseRequest(spec.world_id());
  CallError(s.main(), again, v1::ERROR_CODE_NOT_FOUND);
}

void ListWorldsShowsOpenWorlds(Session& s) {
  const auto a = CreateWorld(s, {}, 23);
  const auto b = CreateWorld(s, {}, 24);
  WorldGuard guard_b(s, b.world_id());
  CloseWorld(s, a.world_id());
  v1::Request list;
  list.mutable_list_worlds();
  const auto reply = CallOk(s.main(), list, v1::Response::kListWorlds).list_worlds();
  bool has_a = false;
  bool has_b = false;
  for (const auto& w : reply.worlds()) {
    has_a |= w.world_id() == a.world_id();
    has_b |= w.world_id() == b.world_id();
  }
  Expect(has_b, "an open world is missing from the list");
  Expect(!has_a, "a closed world is still listed");
  Expect(reply.requests() > 0 && reply.worlds_created() >= 2, "statistics not counted");
}

void Pipelining(Session& s) {
  std::vector<uint64_t> ids;
  v1::Request hello = Handshake();
  v1::Request list;
  list.mutable_list_worlds();
  v1::Request bad = StepRequest(0xdeadULL, v1::ACTION_UP);
  ids.push_back(s.main().Send(hello));
  ids.push_back(s.main().Send(list));
  ids.push_back(s.main().Send(bad));
  const v1::Response::ResultCase expected[] = {v1::Response::kHandshake, v1::Response::kListWorlds,
                                               v1::Response::kError};
  for (size_t i = 0; i < ids.size(); ++i) {
    const auto reply = s.main().Receive();
    Expect(reply.has_value(), fmt::format("reply {} of 3 missing", i + 1));
    Expect(reply->request_id() == ids[i],
           fmt::format("reply {} echoes id {}, expected {} (out of order?)", i + 1,
                       reply->request_id(), ids[i]));
    Expect(reply->result_case() == expected[i],
           fmt::format("reply {} holds {}", i + 1, ResultName(*reply)));
  }
}

void MalformedBytes(Session& s) {
  // Another client's world keeps being served while this one sends garbage.
  auto other = s.Connect();
  auto create = Create({}, 25);
  const auto spec = CallOk(other, create, v1::Response::kCreateWorld).create_world().spec();
  auto reset = ResetRequest(spec.world_id());
  CallOk(other, reset, v1::Response::kObservation);
  for (std::string_view garbage :
       {std::string_view("\xff\xff\xff\xff garbage"), std::string_view("\x0a\x05\x01", 3)}) {
    s.main().SendBytes(garbage);
    const auto reply = s.main().Receive();
    ExpectError(reply, v1::ERROR_CODE_MALFORMED, std::nullopt);
    Expect(reply->request_id() == 0, "a reply to unparseable bytes must carry request_id 0");
  }
  auto step = StepRequest(spec.world_id(), v1::ACTION_UP);
  Expect(CallOk(other, step, v1::Response::kObservation).observation().step() == 1,
         "another client's world was disturbed");
  auto close = CloseRequest(spec.world_id());
  CallOk(other, close, v1::Response::kCloseWorld);
  auto hello = Handshake();
  CallOk(s.main(), hello, v1::Response::kHandshake);
}

void UnknownRequestKind(Session& s) {
  // request_id = 4242 (field 1) and an unknown field 99 (varint 1): a Request with no kind
  // this schema knows, as a newer client's request would look.
  const std::string bytes("\x08\x92\x21\x98\x06\x01", 6);
  s.main().SendBytes(bytes);
  ExpectError(s.main().Receive(), v1::ERROR_CODE_UNKNOWN_REQUEST, 4242);
}

void TooLargeMessage(Session& s) {
  const uint32_t limit = s.hello.max_message_bytes();
  Expect(limit > 0, "no max_message_bytes in the handshake");
  v1::Request big = Handshake();
  big.set_request_id(4343);
  big.mutable_handshake()->set_client_name(std::string(limit + 16, 'x'));
  s.main().SendBytes(big.SerializeAsString());
  const auto reply = s.main().Receive();
  ExpectError(reply, v1::ERROR_CODE_TOO_LARGE, std::nullopt);
  Expect(reply->request_id() == 0 || reply->request_id() == 4343,
         fmt::format("TOO_LARGE reply has request_id {}", reply->request_id()));
  auto hello = Handshake();
  CallOk(s.main(), hello, v1::Response::kHandshake);
}

void GroundTruthOrRefusal(Session& s) {
  const auto spec = CreateWorld(s, {}, 26);
  WorldGuard guard(s, spec.world_id());
  Reset(s, spec.world_id());
  v1::Request request;
  request.mutable_get_ground_truth()->set_world_id(spec.world_id());
  if (!s.HasCapability("ground_truth")) {
    CallError(s.main(), request, v1::ERROR_CODE_PERMISSION_DENIED);
    return;
  }
  const auto truth = CallOk(s.main(), request, v1::Response::kGroundTruth).ground_truth();
  Expect(truth.world_id() == spec.world_id(), "ground truth names another world");
  Expect(truth.puck_x() == kStartPuckX && truth.puck_y() == kStartPuckY && truth.puck_vx() == 3.0 &&
             truth.puck_vy() > -0.5 && truth.puck_vy() < 0.5,
         fmt::format("puck after reset: {}", truth.ShortDebugString()));
  Expect(truth.paddle_y() == kStartPaddleY && truth.left_paddle_x() == kLeftPaddleX &&
             truth.right_paddle_x() == kRightPaddleX,
         "paddles after reset");
  p2p::BitFrame walls(kWidth, kHeight);
  FillRect(walls, 0, 0, kWidth, kWall);
  FillRect(walls, 0, kHeight - kWall, kWidth, kWall);
  Expect(Decode(truth.background()) == walls, "background is not exactly the two walls");
  Expect(truth.objects_size() == 3 && truth.objects(0).name() == "left_paddle" &&
             truth.objects(1).name() == "right_paddle" && truth.objects(2).name() == "puck" &&
             truth.objects(2).x() == truth.puck_x() && truth.objects(0).height() == kPaddleHeight,
         fmt::format("ground truth objects: {}", truth.ShortDebugString()));
  const auto obs = Step(s, spec.world_id(), v1::ACTION_DOWN);
  const auto after = CallOk(s.main(), request, v1::Response::kGroundTruth).ground_truth();
  const auto frame = Decode(obs.frame());
  const auto px = static_cast<int>(std::floor(after.puck_x() + 0.5));
  const auto py = static_cast<int>(std::floor(after.puck_y() + 0.5));
  Expect(frame == ExpectedFrame(after.paddle_y(), px, py),
         "the frame does not show the objects where the ground truth puts them");
  Expect(after.episode() == obs.episode() && after.step() == obs.step(),
         fmt::format("ground truth of episode {} step {} after the frame of episode {} step {}",
                     after.episode(), after.step(), obs.episode(), obs.step()));
}

// Subscribes to `topic` and steps `world` until the subscription is live (ZeroMQ
// subscriptions take effect asynchronously), then drains what was queued.
zmq::socket_t Subscribe(Session& s, const std::string& topic, uint64_t world) {
  zmq::socket_t sub(s.context(), zmq::socket_type::sub);
  sub.set(zmq::sockopt::linger, 0);
  s.options().curve.Apply(sub);
  sub.set(zmq::sockopt::subscribe, topic);
  sub.connect(*s.options().stream_endpoint);
  zmq::pollitem_t item{sub.handle(), 0, ZMQ_POLLIN, 0};
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(s.options().timeout_ms);
  Reset(s, world);
  while (zmq::poll(&item, 1, std::chrono::milliseconds(20)) == 0) {
    Expect(std::chrono::steady_clock::now() < deadline, "no streamed frame for a stepped world");
    if (Step(s, world, v1::ACTION_STEADY).terminated()) Reset(s, world);
  }
  zmq::message_t drop;
  while (zmq::poll(&item, 1, std::chrono::milliseconds(50)) > 0) {
    (void)sub.recv(drop, zmq::recv_flags::none);
  }
  return sub;
}

// The next stream message (topic, frame) within the timeout.
std::pair<std::string, v1::StreamFrame> NextStreamed(Session& s, zmq::socket_t& sub) {
  zmq::pollitem_t item{sub.handle(), 0, ZMQ_POLLIN, 0};
  Expect(zmq::poll(&item, 1, std::chrono::milliseconds(s.options().timeout_ms)) > 0,
         "no streamed frame within the timeout");
  zmq::message_t topic;
  zmq::message_t body;
  Expect(sub.recv(topic, zmq::recv_flags::none).has_value() && topic.more(),
         "stream message is not two frames");
  Expect(sub.recv(body, zmq::recv_flags::none).has_value() && !body.more(),
         "stream message is not two frames");
  v1::StreamFrame frame;
  Expect(frame.ParseFromArray(body.data(), static_cast<int>(body.size())),
         "stream body does not parse as a StreamFrame");
  return {topic.to_string(), frame};
}

void RequireStream(const Session& s) {
  if (!s.options().stream_endpoint) throw CheckSkipped{"no --stream endpoint given"};
}

void StreamCarriesSteps(Session& s) {
  RequireStream(s);
  const auto spec = CreateWorld(s, {}, 27);
  WorldGuard guard(s, spec.world_id());
  auto sub = Subscribe(s, spec.stream_topic(), spec.world_id());
  auto reset_obs = Reset(s, spec.world_id());
  auto [reset_topic, reset_frame] = NextStreamed(s, sub);
  Expect(reset_topic == spec.stream_topic(), fmt::format("topic \"{}\"", reset_topic));
  Expect(reset_frame.action() == v1::ACTION_UNSPECIFIED && reset_frame.observation().step() == 0,
         "a reset's frame is not streamed with action UNSPECIFIED and step 0");
  Expect(Fingerprint(reset_frame.observation()) == Fingerprint(reset_obs),
         "streamed reset frame differs from the reply");
  for (auto action : {v1::ACTION_UP, v1::ACTION_DOWN, v1::ACTION_STEADY}) {
    const auto obs = Step(s, spec.world_id(), action);
    const auto [topic, streamed] = NextStreamed(s, sub);
    Expect(topic == spec.stream_topic(), fmt::format("topic \"{}\"", topic));
    Expect(streamed.action() == action, "streamed frame names another action");
    Expect(Fingerprint(streamed.observation()) == Fingerprint(obs),
           "streamed frame differs from the step reply");
  }
}

void StreamTopicsAreSeparate(Session& s) {
  RequireStream(s);
  const auto mine = CreateWorld(s, {}, 28);
  WorldGuard guard_mine(s, mine.world_id());
  const auto other = CreateWorld(s, {}, 29);
  WorldGuard guard_other(s, other.world_id());
  auto sub = Subscribe(s, mine.stream_topic(), mine.world_id());
  Reset(s, other.world_id());
  Step(s, other.world_id(), v1::ACTION_UP);
  Step(s, mine.world_id(), v1::ACTION_DOWN);
  const auto [topic, streamed] = NextStreamed(s, sub);
  Expect(topic == mine.stream_topic() && streamed.observation().world_id() == mine.world_id(),
         fmt::format("subscriber of {} received {}", mine.stream_topic(), topic));
}

void RealTimeWorldStreams(Session& s) {
  RequireStream(s);
  if (!s.HasCapability("realtime")) throw CheckSkipped{"server does not offer \"realtime\""};
  const auto spec = CreateWorld(s, {}, 30, v1::FRAME_ENCODING_PACKED_BITS, 100.0);
  WorldGuard guard(s, spec.world_id());
  Expect(spec.tick_rate_hz() == 100.0, fmt::format("tick_rate_hz {}", spec.tick_rate_hz()));
  zmq::socket_t sub(s.context(), zmq::socket_type::sub);
  sub.set(zmq::sockopt::linger, 0);
  s.options().curve.Apply(sub);
  sub.set(zmq::sockopt::subscribe, spec.stream_topic());
  sub.connect(*s.options().stream_endpoint);
  Reset(s, spec.world_id());
  // Nobody steps: the server's clock must advance the world on its own.
  const auto [topic, first] = NextStreamed(s, sub);
  v1::StreamFrame last = first;
  for (int i = 0; i < 10; ++i) last = NextStreamed(s, sub).second;
  Expect(topic == spec.stream_topic(), fmt::format("topic \"{}\"", topic));
  Expect(last.observation().step() > first.observation().step() ||
             last.observation().episode() > first.observation().episode(),
         "a real-time world's streamed counters do not advance");
}

void WorldLimit(Session& s) {
  const auto limit = s.options().max_worlds;
  if (!limit) throw CheckSkipped{"no --max-worlds given"};
  v1::Request list;
  list.mutable_list_worlds();
  const int open = CallOk(s.main(), list, v1::Response::kListWorlds).list_worlds().worlds_size();
  std::vector<std::unique_ptr<WorldGuard>> guards;
  for (int i = open; i < *limit; ++i) {
    guards.push_back(std::make_unique<WorldGuard>(s, CreateWorld(s, {}, 40).world_id()));
  }
  auto one_more = Create({}, 41);
  CallError(s.main(), one_more, v1::ERROR_CODE_RESOURCE_EXHAUSTED);
  if (!guards.empty()) {  // closing one of ours makes room again
    guards.pop_back();
    guards.push_back(std::make_unique<WorldGuard>(s, CreateWorld(s, {}, 42).world_id()));
  }
}

// --- batches (capability "batch") ------------------------------------------------------------

void RequireBatch(const Session& s) {
  if (!s.HasCapability("batch")) throw CheckSkipped{"server does not offer \"batch\""};
}

// A Batch request; each item is a reset (action < 0) or a step with that raw action value.
v1::Request BatchRequest(const std::vector<std::pair<uint64_t, int>>& items) {
  v1::Request r;
  auto* batch = r.mutable_batch();
  for (const auto& [world, action] : items) {
    auto* item = batch->add_items();
    if (action < 0) {
      item->mutable_reset()->set_world_id(world);
    } else {
      auto* step = item->mutable_step();
      step->set_world_id(world);
      v1::Step::GetReflection()->SetEnumValue(
          step, v1::Step::GetDescriptor()->FindFieldByName("action"), action);
    }
  }
  return r;
}

constexpr int kResetItem = -1;

// Sends a batch and returns its reply, which must hold one result per item.
v1::BatchReply CallBatch(Session& s, const std::vector<std::pair<uint64_t, int>>& items) {
  auto request = BatchRequest(items);
  auto reply = CallOk(s.main(), request, v1::Response::kBatch).batch();
  Expect(reply.results_size() == static_cast<int>(items.size()),
         fmt::format("{} results for {} items", reply.results_size(), items.size()));
  return reply;
}

const v1::Observation& ResultObservation(const v1::BatchReply& reply, int i) {
  const auto& r = reply.results(i);
  if (r.has_error()) {
    throw CheckFailure{fmt::format("item {} failed: {} {}", i, v1::ErrorCode_Name(r.error().code()),
                                   r.error().message())};
  }
  Expect(r.has_observation(), fmt::format("result {} holds neither error nor observation", i));
  return r.observation();
}

void ExpectItemError(const v1::BatchReply& reply, int i, v1::ErrorCode code) {
  const auto& r = reply.results(i);
  Expect(r.has_error(),
         fmt::format("item {}: expected {}, got an observation", i, v1::ErrorCode_Name(code)));
  Expect(r.error().code() == code,
         fmt::format("item {}: expected {}, got {} ({})", i, v1::ErrorCode_Name(code),
                     v1::ErrorCode_Name(r.error().code()), r.error().message()));
  Expect(!r.error().message().empty(), fmt::format("item {}'s error has no message", i));
}

void HandshakeAdvertisesBatch(Session& s) {
  RequireBatch(s);
  Expect(s.hello.max_batch_items() > 0, "capability \"batch\" with max_batch_items 0");
}

void BatchRunsItemsAsSingleRequests(Session& s) {
  RequireBatch(s);
  constexpr int kWorlds = 3;
  std::vector<uint64_t> batched;
  std::vector<uint64_t> single;
  std::vector<std::unique_ptr<WorldGuard>> guards;
  for (int i = 0; i < kWorlds; ++i) {
    batched.push_back(CreateWorld(s, {}, 50 + i).world_id());
    single.push_back(CreateWorld(s, {}, 50 + i).world_id());
    guards.push_back(std::make_unique<WorldGuard>(s, batched.back()));
    guards.push_back(std::make_unique<WorldGuard>(s, single.back()));
  }
  std::vector<std::pair<uint64_t, int>> items;
  items.reserve(batched.size());
  for (uint64_t w : batched) items.emplace_back(w, kResetItem);
  p2p::Rng rng(8);
  for (int turn = 0; turn < 120; ++turn) {
    const auto reply = CallBatch(s, items);
    std::vector<std::pair<uint64_t, int>> next;
    for (int i = 0; i < kWorlds; ++i) {
      const auto& got = ResultObservation(reply, i);
      Expect(got.world_id() == batched[i], fmt::format("result {} names another world", i));
      const auto expected = items[i].second == kResetItem
                                ? Reset(s, single[i])
                                : Step(s, single[i], static_cast<v1::Action>(items[i].second));
      Expect(Fingerprint(got) == Fingerprint(expected),
             fmt::format("turn {} item {}: the batch's observation differs from the single "
                         "request's on a world of the same seed",
                         turn, i));
      const int action = static_cast<int>(1 + rng.UniformInt(3));
      next.emplace_back(batched[i], got.terminated() || got.truncated() ? kResetItem : action);
    }
    items = std::move(next);
  }
}

void BatchItemsFailOnTheirOwn(Session& s) {
  RequireBatch(s);
  const auto good = CreateWorld(s, {}, 60).world_id();
  WorldGuard guard_good(s, good);
  const auto fresh = CreateWorld(s, {}, 61).world_id();
  WorldGuard guard_fresh(s, fresh);
  const auto closed = CreateWorld(s, {}, 62).world_id();
  CloseWorld(s, closed);
  Reset(s, good);
  const auto reply = CallBatch(s, {{good, v1::ACTION_UP},
                                   {0xdeadbeefULL, v1::ACTION_UP},
                                   {closed, v1::ACTION_DOWN},
                                   {good, v1::ACTION_UNSPECIFIED},
                                   {good, 99},
                                   {fresh, v1::ACTION_UP},
                                   {closed, kResetItem},
                                   {good, v1::ACTION_DOWN}});
  Expect(ResultObservation(reply, 0).step() == 1, "the first good step is not step 1");
  ExpectItemError(reply, 1, v1::ERROR_CODE_NOT_FOUND);
  ExpectItemError(reply, 2, v1::ERROR_CODE_NOT_FOUND);
  ExpectItemError(reply, 3, v1::ERROR_CODE_INVALID_ARGUMENT);
  ExpectItemError(reply, 4, v1::ERROR_CODE_INVALID_ARGUMENT);
  ExpectItemError(reply, 5, v1::ERROR_CODE_FAILED_PRECONDITION);
  ExpectItemError(reply, 6, v1::ERROR_CODE_NOT_FOUND);
  Expect(ResultObservation(reply, 7).step() == 2,
         "the last good step is not step 2: a bad item stepped the world");
}

void EmptyBatch(Session& s) {
  RequireBatch(s);
  const auto reply = CallBatch(s, {});
  Expect(reply.results_size() == 0, "an empty batch got results");
}

void OversizedBatch(Session& s) {
  RequireBatch(s);
  const uint32_t limit = s.hello.max_batch_items();
  const auto spec = CreateWorld(s, {}, 63);
  WorldGuard guard(s, spec.world_id());
  Reset(s, spec.world_id());
  std::vector<std::pair<uint64_t, int>> items(limit + 1, {spec.world_id(), v1::ACTION_UP});
  auto request = BatchRequest(items);
  CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
  Expect(Step(s, spec.world_id(), v1::ACTION_UP).step() == 1,
         "the refused batch stepped the world");
  // A batch within the limit is served (at most 16 items: the episode lasts longer).
  const uint32_t within = std::min<uint32_t>(limit, 16);
  items.resize(within);
  const auto reply = CallBatch(s, items);
  Expect(ResultObservation(reply, static_cast<int>(within) - 1).step() == within + 1,
         fmt::format("a batch of {} steps did not take them all", within));
}

// Steps a PACKED_BITS and a ROW_RUNS world of the same seed and `config` with the same
// actions: their frames must be the same pixels.
void ExpectRowRunsMatchPacked(Session& s, const v1::WorldConfig& config, uint64_t seed) {
  const auto packed = CreateWorld(s, config, seed);
  WorldGuard guard_packed(s, packed.world_id());
  const auto runs = CreateWorld(s, config, seed, v1::FRAME_ENCODING_ROW_RUNS);
  WorldGuard guard_runs(s, runs.world_id());
  Expect(runs.encoding() == v1::FRAME_ENCODING_ROW_RUNS, "spec does not state ROW_RUNS");
  auto a = Reset(s, packed.world_id());
  auto b = Reset(s, runs.world_id());
  p2p::Rng rng(seed);
  for (int i = 0; i < 60; ++i) {
    Expect(b.frame().encoding() == v1::FRAME_ENCODING_ROW_RUNS, "frame not ROW_RUNS-encoded");
    Expect(Decode(a.frame()) == Decode(b.frame()), fmt::format("frames differ at step {}", i));
    if (a.terminated() || a.truncated()) {
      a = Reset(s, packed.world_id());
      b = Reset(s, runs.world_id());
      continue;
    }
    const auto action = static_cast<v1::Action>(1 + rng.UniformInt(3));
    a = Step(s, packed.world_id(), action);
    b = Step(s, runs.world_id(), action);
  }
}

void RowRunsEncoding(Session& s) {
  const auto& encodings = s.hello.encodings();
  if (std::find(encodings.begin(), encodings.end(), v1::FRAME_ENCODING_ROW_RUNS) ==
      encodings.end()) {
    auto request = Create({}, 64, v1::FRAME_ENCODING_ROW_RUNS);
    CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
    return;
  }
  ExpectRowRunsMatchPacked(s, {}, 64);
  v1::WorldConfig noisy;
  noisy.set_pixel_noise(0.01);
  ExpectRowRunsMatchPacked(s, noisy, 65);
}

// --- FRAME_ENCODING_ROW_DELTA (a server that lists it in HandshakeReply.encodings) -----------

bool OffersRowDelta(const Session& s) {
  const auto& encodings = s.hello.encodings();
  return std::find(encodings.begin(), encodings.end(), v1::FRAME_ENCODING_ROW_DELTA) !=
         encodings.end();
}

// The frame a ROW_DELTA `frame` makes of `base` (proto/pong/v1/pong.proto), checking every rule
// of the format: the listed rows in increasing order, within the height, each as ROW_RUNS
// writes a row (maximal runs within the width), each one that differs from the base.
p2p::BitFrame ApplyRowDelta(const v1::Frame& frame, const p2p::BitFrame& base) {
  Expect(frame.width() == static_cast<uint32_t>(base.width()) &&
             frame.height() == static_cast<uint32_t>(base.height()),
         fmt::format("ROW_DELTA frame is {} x {}, its base {} x {}", frame.width(), frame.height(),
                     base.width(), base.height()));
  p2p::BitFrame out = base;
  const std::string& data = frame.data();
  size_t at = 0;
  uint64_t next = 0;
  while (at < data.size()) {
    const uint64_t y = next + RowRunsVarint(data, at);
    Expect(y < static_cast<uint64_t>(base.height()),
           fmt::format("ROW_DELTA frame {} lists row {}, past the height", frame.number(), y));
    const int row = static_cast<int>(y);
    for (int x = 0; x < out.width(); ++x) out.Set(x, row, false);
    DrawRow(data, at, "ROW_DELTA", row, out);
    bool differs = false;
    for (int px = 0; px < out.width() && !differs; ++px) {
      differs = out.Get(px, row) != base.Get(px, row);
    }
    Expect(differs,
           fmt::format("ROW_DELTA frame {} lists row {}, which did not change", frame.number(), y));
    next = y + 1;
  }
  return out;
}

// Follows a ROW_DELTA world's frames: each reply frame numbered one more than the last, a key
// frame (ROW_RUNS) where `key` says so, else a delta applied to the frame held.
class DeltaFollower {
 public:
  const p2p::BitFrame& Take(const v1::Frame& frame, bool key) {
    Expect(frame.number() == number_ + 1,
           fmt::format("frame number {} after frame {}", frame.number(), number_));
    number_ = frame.number();
    if (key) {
      Expect(frame.encoding() == v1::FRAME_ENCODING_ROW_RUNS,
             fmt::format("key frame {} is {}, not ROW_RUNS", frame.number(),
                         v1::FrameEncoding_Name(frame.encoding())));
      held_ = Decode(frame);
    } else {
      Expect(frame.encoding() == v1::FRAME_ENCODING_ROW_DELTA,
             fmt::format("step frame {} is {}, not ROW_DELTA", frame.number(),
                         v1::FrameEncoding_Name(frame.encoding())));
      held_ = ApplyRowDelta(frame, held_);
    }
    return held_;
  }

 private:
  uint64_t number_ = 0;
  p2p::BitFrame held_;
};

void RequireRowDelta(Session& s) {
  if (!OffersRowDelta(s)) {
    auto request = Create({}, 70, v1::FRAME_ENCODING_ROW_DELTA);
    CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
    throw CheckSkipped{"server does not offer FRAME_ENCODING_ROW_DELTA (and refuses it)"};
  }
}

v1::Observation FullFrameStep(Session& s, uint64_t world, v1::Action action) {
  auto request = StepRequest(world, action);
  request.mutable_step()->set_full_frame(true);
  return CallOk(s.main(), request, v1::Response::kObservation).observation();
}

// A PACKED_BITS and a ROW_DELTA world of the same seed stepped alike show the same frames:
// a Reset's is a key frame numbered 1, each Step's a delta against the previous reply frame, a
// Step with full_frame a key frame, a failed request numbers nothing.
void RowDeltaEncoding(Session& s) {
  RequireRowDelta(s);
  const auto packed = CreateWorld(s, {}, 71);
  WorldGuard guard_packed(s, packed.world_id());
  const auto delta = CreateWorld(s, {}, 71, v1::FRAME_ENCODING_ROW_DELTA);
  WorldGuard guard_delta(s, delta.world_id());
  Expect(delta.encoding() == v1::FRAME_ENCODING_ROW_DELTA, "spec does not state ROW_DELTA");
  DeltaFollower follower;
  auto a = Reset(s, packed.world_id());
  Expect(Decode(a.frame()) == follower.Take(Reset(s, delta.world_id()).frame(), true),
         "the first frames differ");
  p2p::Rng rng(71);
  for (int i = 0; i < 200; ++i) {
    if (a.terminated() || a.truncated()) {
      a = Reset(s, packed.world_id());
      Expect(Decode(a.frame()) == follower.Take(Reset(s, delta.world_id()).frame(), true),
             fmt::format("frames differ after the reset at step {}", i));
      continue;
    }
    const auto action = static_cast<v1::Action>(1 + rng.UniformInt(3));
    a = Step(s, packed.world_id(), action);
    const bool key = i % 50 == 7;
    const auto b =
        key ? FullFrameStep(s, delta.world_id(), action) : Step(s, delta.world_id(), action);
    Expect(Decode(a.frame()) == follower.Take(b.frame(), key),
           fmt::format("frames differ at step {}", i));
    if (i == 20) {  // a refused step sends no frame
      auto bad = StepRequest(delta.world_id(), 99);
      CallError(s.main(), bad, v1::ERROR_CODE_INVALID_ARGUMENT);
    }
  }
}

void RowDeltaNeedsLockStep(Session& s) {
  RequireRowDelta(s);
  auto request = Create({}, 72, v1::FRAME_ENCODING_ROW_DELTA, 30);
  CallError(s.main(), request, v1::ERROR_CODE_INVALID_ARGUMENT);
}

// Batch Step items follow the rule of Step requests, each with its own full_frame.
void RowDeltaInBatches(Session& s) {
  RequireRowDelta(s);
  RequireBatch(s);
  const auto packed = CreateWorld(s, {}, 73);
  WorldGuard guard_packed(s, packed.world_id());
  std::vector<uint64_t> worlds;
  std::vector<std::unique_ptr<WorldGuard>> guards;
  for (int i = 0; i < 2; ++i) {
    worlds.push_back(CreateWorld(s, {}, 73, v1::FRAME_ENCODING_ROW_DELTA).world_id());
    guards.push_back(std::make_unique<WorldGuard>(s, worlds.back()));
  }
  std::vector<DeltaFollower> followers(worlds.size());
  auto a = Reset(s, packed.world_id());
  p2p::Rng rng(73);
  for (int t = 0; t < 40 && !a.terminated() && !a.truncated(); ++t) {
    const int action = t == 0 ? kResetItem : static_cast<int>(1 + rng.UniformInt(3));
    if (t > 0) a = Step(s, packed.world_id(), static_cast<v1::Action>(action));
    auto request = BatchRequest({{worlds[0], action}, {worlds[1], action}});
    const bool full = t % 9 == 4;  // world 1 asks full frames now and then; world 0 never
    if (full) request.mutable_batch()->mutable_items(1)->mutable_step()->set_full_frame(true);
    const auto reply = CallOk(s.main(), request, v1::Response::kBatch).batch();
    Expect(reply.results_size() == 2, "a batch of 2 items got another number of results");
    for (int i = 0; i < 2; ++i) {
      const bool key = t == 0 || (i == 1 && full);
      Expect(Decode(a.frame()) == followers[i].Take(ResultObservation(reply, i).frame(), key),
             fmt::format("world {}'s frame differs at tick {}", i, t));
    }
  }
}

struct Check {
  const char* name;
  void (*run)(Session&);
};

constexpr Check kChecks[] = {
    {"handshake.version_1", HandshakeVersion1},
    {"handshake.advertises_limits", HandshakeAdvertisesLimits},
    {"handshake.version_mismatch", HandshakeVersionMismatch},
    {"handshake.req_socket", HandshakeFromReqSocket},
    {"create.defaults", CreateWithDefaults},
    {"create.overrides", CreateWithOverrides},
    {"create.bad_config", CreateRejectsBadConfig},
    {"create.bad_encoding", CreateRejectsUnknownEncoding},
    {"create.scheduled_changes", CreateWithScheduledChanges},
    {"create.bad_changes", CreateRejectsBadChanges},
    {"reset.first_frame", ResetGivesTheFirstFrame},
    {"step.paddles_and_puck", StepMovesPaddlesAndPuck},
    {"step.paddles_stop_at_walls", PaddlesStopAtWalls},
    {"step.miss_terminates", MissGivesMinusOneAndTerminates},
    {"step.hit_rewards", HitGivesPlusOne},
    {"step.centre_band", CentreBandHitsScoreNothing},
    {"step.truncates_at_cap", TruncatesAtTheStepCap},
    {"step.before_reset", StepBeforeReset},
    {"step.bad_action", StepRejectsBadActions},
    {"world.unknown_id", UnknownWorld},
    {"determinism.same_seed", SameSeedSameRun},
    {"determinism.reset_seed", ResetSeedReseeds},
    {"determinism.different_seeds", DifferentSeedsDiffer},
    {"encoding.bytes", BytesEncoding},
    {"encoding.row_runs", RowRunsEncoding},
    {"encoding.row_delta", RowDeltaEncoding},
    {"encoding.row_delta_lock_step", RowDeltaNeedsLockStep},
    {"encoding.row_delta_batch", RowDeltaInBatches},
    {"close.forgets_world", CloseWorldForgetsIt},
    {"list.open_worlds", ListWorldsShowsOpenWorlds},
    {"protocol.pipelining", Pipelining},
    {"batch.handshake", HandshakeAdvertisesBatch},
    {"batch.same_as_single_requests", BatchRunsItemsAsSingleRequests},
    {"batch.bad_items", BatchItemsFailOnTheirOwn},
    {"batch.empty", EmptyBatch},
    {"batch.oversized", OversizedBatch},
    {"errors.malformed", MalformedBytes},
    {"errors.unknown_request", UnknownRequestKind},
    {"errors.too_large", TooLargeMessage},
    {"ground_truth", GroundTruthOrRefusal},
    {"stream.lockstep_frames", StreamCarriesSteps},
    {"stream.topic_per_world", StreamTopicsAreSeparate},
    {"stream.realtime", RealTimeWorldStreams},
    {"limits.max_worlds", WorldLimit},
};

// Whether `options.only` selects the check called `name`; the first check, the handshake, always
// runs.
bool Selected(const ConformanceOptions& options, std::string_view name) {
  return options.only.empty() || name == kChecks[0].name ||
         std::any_of(options.only.begin(), options.only.end(),
                     [&](const std::string& prefix) { return name.starts_with(prefix); });
}

}  // namespace

std::vector<CheckResult> RunConformance(const ConformanceOptions& options,
                                        const std::function<void(const CheckResult&)>& report) {
  std::vector<CheckResult> results;
  Session session(options);
  for (const auto& check : kChecks) {
    if (!Selected(options, check.name)) continue;
    CheckResult result;
    result.name = check.name;
    try {
      check.run(session);
      result.passed = true;
    } catch (const CheckFailure& failure) {
      result.detail = failure.what;
    } catch (const CheckSkipped& skipped) {
      result.skipped = true;
      result.detail = skipped.why;
    } catch (const std::exception& e) {  // zmq or protobuf trouble: this check fails
      result.detail = fmt::format("exception: {}", e.what());
    }
    if (report) report(result);
    results.push_back(std::move(result));
  }
  return results;
}

}  // namespace pong::conformance
