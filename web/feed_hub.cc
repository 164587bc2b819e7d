#include "web/feed_hub.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <nlohmann/json.hpp>
#include <zmq.hpp>

#include "pong/client/frame_decoding.h"
#include "pong/client/stream_subscriber.h"
#include "pong/telemetry/v1/telemetry.pb.h"
#include "web/frame_message.h"
#include "web/log.h"

namespace pong::web {

struct FeedHub::Feed {
  WorldRef world;
  std::atomic<bool> stop{false};
  std::atomic<bool> done{false};
  std::atomic<bool> telemetry_done{true};
  std::atomic<bool> truth_done{false};
  p2p::Mutex mutex;
  std::vector<std::weak_ptr<FrameSink>> sinks GUARDED_BY(mutex);
  // Frames received so far, and `wake` notified at each: the ground truth is asked after them.
  uint64_t frames GUARDED_BY(mutex) = 0;
  std::condition_variable wake;
  // Whether the server serves this world's ground truth, and why not ("truth_status" JSON);
  // null until known.
  std::shared_ptr<const std::string> truth_status GUARDED_BY(mutex);
  std::thread thread;
  std::thread telemetry;  // only with telemetry endpoints
  std::thread truth;
};

FeedHub::FeedHub(std::vector<std::string> servers, std::vector<std::string> streams,
                 std::vector<std::string> telemetry, pong::client::ClientOptions options)
    : servers_(std::move(servers)),
      streams_(std::move(streams)),
      telemetry_(std::move(telemetry)),
      options_(std::move(options)) {}

namespace {

void Join(std::thread& thread) {
  if (thread.joinable()) thread.join();
}

}  // namespace

FeedHub::~FeedHub() {
  std::map<WorldRef, std::unique_ptr<Feed>> feeds;
  std::vector<std::unique_ptr<Feed>> stopping;
  {
    p2p::MutexLock lock(mutex_);
    feeds.swap(feeds_);
    stopping.swap(stopping_);
  }
  for (auto& [world, feed] : feeds) feed->stop.store(true);
  for (auto& [world, feed] : feeds) {
    Join(feed->thread);
    Join(feed->telemetry);
    Join(feed->truth);
  }
  for (auto& feed : stopping) {
    Join(feed->thread);
    Join(feed->telemetry);
    Join(feed->truth);
  }
}

void FeedHub::Watch(WorldRef world, const std::shared_ptr<FrameSink>& sink) {
  p2p::MutexLock lock(mutex_);
  ReapStopped();
  auto& feed = feeds_[world];
  if (!feed) {
    feed = std::make_unique<Feed>();
    feed->world = world;
    feed->thread = std::thread([this, raw = feed.get()] { Run(*raw); });
    if (!telemetry_.empty()) {
      feed->telemetry_done.store(false);
      feed->telemetry = std::thread([this, raw = feed.get()] { RunTelemetry(*raw); });
    }
    feed->truth = std::thread([this, raw = feed.get()] { RunTruth(*raw); });
  }
  p2p::MutexLock sinks_lock(feed->mutex);
  feed->sinks.push_back(sink);
  if (feed->truth_status) sink->OfferText(feed->truth_status);
}

void FeedHub::Unwatch(WorldRef world, const FrameSink* sink) {
  p2p::MutexLock lock(mutex_);
  ReapStopped();
  const auto it = feeds_.find(world);
  if (it == feeds_.end()) return;
  bool empty = false;
  {
    p2p::MutexLock sinks_lock(it->second->mutex);
    auto& sinks = it->second->sinks;
    std::erase_if(sinks, [&](const std::weak_ptr<FrameSink>& s) {
      const auto held = s.lock();
      return held == nullptr || held.get() == sink;
    });
    empty = sinks.empty();
  }
  if (!empty) return;
  it->second->stop.store(true);
  stopping_.push_back(std::move(it->second));
  feeds_.erase(it);
}

void FeedHub::ReapStopped() {
  std::erase_if(stopping_, [](std::unique_ptr<Feed>& feed) {
    if (!feed->done.load() || !feed->telemetry_done.load() || !feed->truth_done.load()) {
      return false;
    }
    Join(feed->thread);
    Join(feed->telemetry);
    Join(feed->truth);
    return true;
  });
}

std::optional<std::pair<int, int>> FeedHub::FrameSize(WorldRef world) const {
  p2p::MutexLock lock(mutex_);
  const auto it = sizes_.find(world);
  if (it == sizes_.end()) return std::nullopt;
  return it->second;
}

size_t FeedHub::feeds() const {
  p2p::MutexLock lock(mutex_);
  return feeds_.size();
}

void FeedHub::Run(Feed& feed) {
  const auto& stream = streams_[static_cast<size_t>(feed.world.source)];
  auto subscriber = pong::client::StreamSubscriber::Connect(stream, feed.world.world_id, options_);
  if (!subscriber.ok()) {
    Log(LogLevel::kError, fmt::format("cannot watch world {} at {}: {}", feed.world.world_id,
                                      stream, subscriber.status().message()));
    feed.done.store(true);
    return;
  }
  p2p::BitFrame checked;
  bool size_known = false;
  while (!feed.stop.load()) {
    auto message = subscriber->Next(100);
    if (!message) continue;
    const auto received = std::chrono::system_clock::now().time_since_epoch();
    frames_received_.fetch_add(1);
    if (!pong::client::DecodeFrame(message->observation().frame(), checked).ok()) {
      bad_frames_.fetch_add(1);
      continue;
    }
    if (!size_known) {
      p2p::MutexLock lock(mutex_);
      sizes_[feed.world] = {checked.width(), checked.height()};
      size_known = true;
    }
    auto bytes = std::make_shared<const std::string>(
        EncodeFrameMessage(static_cast<uint16_t>(feed.world.source), *message,
                           std::chrono::duration<double, std::milli>(received).count()));
    Offer(feed, bytes, /*text=*/false);
    {
      p2p::MutexLock lock(feed.mutex);
      ++feed.frames;
    }
    feed.wake.notify_one();
  }
  feed.done.store(true);
}

void FeedHub::Offer(Feed& feed, const std::shared_ptr<const std::string>& message, bool text) {
  std::vector<std::shared_ptr<FrameSink>> sinks;
  {
    p2p::MutexLock lock(feed.mutex);
    for (const auto& weak : feed.sinks) {
      if (auto sink = weak.lock()) sinks.push_back(std::move(sink));
    }
  }
  for (const auto& sink : sinks) {
    if (text) {
      sink->OfferText(message);
    } else {
      sink->Offer(feed.world, message);
    }
  }
}

namespace {

// Base64 (RFC 4648, with padding) of `bytes`: the learned background in JSON.
std::string Base64(std::string_view bytes) {
  static constexpr char kDigits[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    uint32_t group = 0;
    for (size_t j = 0; j < 3; ++j) {
      group = (group << 8) | (j < n ? static_cast<uint8_t>(bytes[i + j]) : 0u);
    }
    for (size_t j = 0; j < 4; ++j) {
      out += j <= n ? kDigits[(group >> (18 - 6 * j)) & 63] : '=';
    }
  }
  return out;
}

nlohmann::json LearnedJson(const pong::telemetry::v1::Learned& learned) {
  nlohmann::json objects = nlohmann::json::array();
  for (const auto& o : learned.objects()) {
    nlohmann::json percepts = nlohmann::json::array();
    for (const auto& p : o.percepts()) {
      percepts.push_back({{"name", p.name()}, {"static", p.is_static()}, {"mean", p.mean()}});
    }
    objects.push_back({{"name", o.name()}, {"presence", o.presence()}, {"percepts", percepts}});
  }
  nlohmann::json json = {{"width", learned.width()},
                         {"height", learned.height()},
                         {"background", Base64(learned.background())},
                         {"objects", objects},
                         {"surface_variables", learned.surface_variables()},
                         {"derived_variables", learned.derived_variables()},
                         {"variables_in_use", learned.variables_in_use()},
                         {"refinement", nullptr}};
  if (learned.has_refinement()) {
    const auto& r = learned.refinement();
    nlohmann::json contributions = nlohmann::json::array();
    for (const auto& c : r.contributions()) {
      contributions.push_back(
          {{"variable", c.variable()}, {"mean_hits", c.mean_hits()}, {"kept", c.kept()}});
    }
    json["refinement"] = {{"after_episode", r.after_episode()},
                          {"method", r.method()},
                          {"contributions", contributions},
                          {"kept", r.kept()},
                          {"redundant", r.redundant()},
                          {"kept_all_fallback", r.kept_all_fallback()},
                          {"evaluation_episodes", r.evaluation_episodes()}};
  }
  return json;
}

// A pong.telemetry.v1.Telemetry as the page's JSON (docs/WEB.md, "The WebSocket"): ids as
// strings, NaN as null.
std::string TelemetryJson(uint16_t source, const pong::telemetry::v1::Telemetry& message) {
  nlohmann::json json = {{"source", source},
                         {"world", std::to_string(message.world_id())},
                         {"agent", message.agent()},
                         {"agent_seed", std::to_string(message.agent_seed())},
                         {"trial", message.trial()}};
  if (message.has_learned()) {
    json["type"] = "learned";
    json["learned"] = LearnedJson(message.learned());
    return json.dump();
  }
  nlohmann::json objects = nlohmann::json::array();
  const auto& perceived = message.perceived();
  for (const auto& o : perceived.objects()) {
    nlohmann::json object = {{"name", o.name()}, {"tracked", o.tracked()}};
    if (o.tracked()) {
      object["box"] = {o.box().left(), o.box().top(), o.box().right(), o.box().bottom()};
      object["centroid"] = {o.centroid_x(), o.centroid_y()};
    }
    objects.push_back(std::move(object));
  }
  nlohmann::json surface = nlohmann::json::array();
  for (const auto& v : perceived.surface()) surface.push_back({v.name(), v.value()});
  // Qualitative values as the page prints them; null where the variable has none.
  static constexpr const char* kQualNames[] = {nullptr, "[-]", "[0]", "[+]"};
  nlohmann::json derived = nlohmann::json::array();
  for (const auto& v : perceived.derived()) {
    const int q = v.qual();
    const char* qual = q >= 1 && q <= 3 ? kQualNames[q] : nullptr;
    derived.push_back(
        {v.name(), v.value(), qual ? nlohmann::json(qual) : nlohmann::json(), v.in_use()});
  }
  json["type"] = "perceived";
  json["episode"] = perceived.episode();
  json["step"] = perceived.step();
  json["action"] = perceived.action();
  json["reward"] = perceived.reward();
  json["objects"] = objects;
  json["surface"] = surface;
  json["derived"] = derived;
  return json.dump();
}

}  // namespace

void FeedHub::RunTelemetry(Feed& feed) {
  zmq::context_t context(1);
  zmq::socket_t socket(context, zmq::socket_type::sub);
  try {
    socket.set(zmq::sockopt::rcvtimeo, 100);
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::subscribe, fmt::format("world/{}/", feed.world.world_id));
    for (const auto& endpoint : telemetry_) socket.connect(endpoint);
  } catch (const zmq::error_t& e) {
    Log(LogLevel::kError, fmt::format("cannot subscribe to telemetry: {}", e.what()));
    feed.telemetry_done.store(true);
    return;
  }
  pong::telemetry::v1::Telemetry message;
  zmq::message_t topic;
  zmq::message_t body;
  while (!feed.stop.load()) {
    if (!socket.recv(topic)) continue;
    if (!topic.more() || !socket.recv(body)) continue;
    while (body.more()) (void)socket.recv(body);  // a message of more frames is not ours
    if (!message.ParseFromArray(body.data(), static_cast<int>(body.size())) ||
        message.world_id() != feed.world.world_id) {
      continue;
    }
    telemetry_received_.fetch_add(1);
    Offer(feed,
          std::make_shared<const std::string>(
              TelemetryJson(static_cast<uint16_t>(feed.world.source), message)),
          /*text=*/true);
  }
  feed.telemetry_done.store(true);
}

namespace {

// A GroundTruth as the page's JSON (docs/WEB.md, "The WebSocket").
std::string TruthJson(uint16_t source, const pong::v1::GroundTruth& truth) {
  nlohmann::json objects = nlohmann::json::array();
  for (const auto& o : truth.objects()) {
    objects.push_back({{"name", o.name()},
                       {"x", o.x()},
                       {"y", o.y()},
                       {"width", o.width()},
                       {"height", o.height()},
                       {"vx", o.vx()},
                       {"vy", o.vy()}});
  }
  return nlohmann::json{{"type", "truth"},
                        {"source", source},
                        {"world", std::to_string(truth.world_id())},
                        {"episode", truth.episode()},
                        {"step", truth.step()},
                        {"objects", objects}}
      .dump();
}

}  // namespace

void FeedHub::SetTruthStatus(Feed& feed, bool available, std::string_view reason,
                             std::string_view message) {
  auto status = std::make_shared<const std::string>(nlohmann::json{
      {"type", "truth_status"},
      {"source", feed.world.source},
      {"world", std::to_string(feed.world.world_id)},
      {"available", available},
      {"reason", reason},
      {"message", message}}.dump());
  {
    p2p::MutexLock lock(feed.mutex);
    feed.truth_status = status;
  }
  Offer(feed, status, /*text=*/true);
}

void FeedHub::RunTruth(Feed& feed) {
  const auto& server = servers_[static_cast<size_t>(feed.world.source)];
  const uint64_t id = feed.world.world_id;
  auto options = options_;
  options.client_name = "pong-web ground truth";
  options.timeout_ms = std::min(options.timeout_ms, 1000);  // a feed stops within it
  const auto pause = [&feed] {                              // a second, or until the feed stops
    for (int i = 0; i < 10 && !feed.stop.load(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  };
  std::optional<pong::client::Client> client;
  while (!client && !feed.stop.load()) {
    auto connected = pong::client::Client::Connect(server, options);
    if (connected.ok()) {
      client.emplace(std::move(connected).value());
    } else {
      SetTruthStatus(feed, false, "unreachable",
                     fmt::format("no ground truth for now: {}", connected.status().message()));
      pause();
    }
  }
  if (!client) {
    feed.truth_done.store(true);
    return;
  }
  const auto& capabilities = client->server_info().capabilities();
  if (std::find(capabilities.begin(), capabilities.end(), "ground_truth") == capabilities.end()) {
    SetTruthStatus(feed, false, "not_served",
                   fmt::format("no ground truth: the server at {} does not serve it (a server "
                               "started with --ground-truth serves it to a world's owner)",
                               server));
    feed.truth_done.store(true);
    return;
  }
  using Clock = std::chrono::steady_clock;
  uint64_t asked_after = 0;  // frames received when the truth was last asked for
  auto next = Clock::now();
  bool available = false;
  while (!feed.stop.load()) {
    {
      p2p::MutexLock lock(feed.mutex);
      const auto deadline = Clock::now() + std::chrono::milliseconds(100);
      while (feed.frames == asked_after && lock.WaitUntil(feed.wake, deadline)) {
      }
      if (feed.frames == asked_after) continue;
      asked_after = feed.frames;
    }
    std::this_thread::sleep_until(next);
    next = Clock::now() + std::chrono::microseconds(1'000'000 / kMaxTruthPerSecond);
    auto truth = client->GetGroundTruth(id);
    if (truth.ok()) {
      if (!available) {
        SetTruthStatus(feed, true, "served",
                       fmt::format("ground truth from the server at {}", server));
        available = true;
      }
      truth_received_.fetch_add(1);
      Offer(feed,
            std::make_shared<const std::string>(
                TruthJson(static_cast<uint16_t>(feed.world.source), truth.value())),
            /*text=*/true);
      continue;
    }
    available = false;
    const auto& status = truth.status();
    if (status.code() == p2p::StatusCode::kFailedPrecondition) {
      // PERMISSION_DENIED: the world is another client's (the capability says it is served).
      SetTruthStatus(feed, false, "not_owner",
                     fmt::format("no ground truth: the server at {} serves it to a world's "
                                 "owner only, and world {} is another client's ({})",
                                 server, id, status.message()));
      break;
    }
    if (status.code() == p2p::StatusCode::kNotFound) {
      SetTruthStatus(feed, false, "closed", fmt::format("no ground truth: {}", status.message()));
      break;
    }
    SetTruthStatus(feed, false, "unreachable",
                   fmt::format("no ground truth for now: {}", status.message()));
    pause();
  }
  feed.truth_done.store(true);
}

}  // namespace pong::web
