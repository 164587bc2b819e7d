#include "server/zap_handler.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <array>
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>
#include <zmq.hpp>

namespace pong::server {
namespace {

constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";
// How often the thread looks at its stop flag between requests.
constexpr int kPollMs = 100;
// A refused client retries about every 100 ms until its timeout: refusals are logged at most
// once per kRefusalLogEvery, the next line saying how many were not.
constexpr auto kRefusalLogEvery = std::chrono::seconds(1);

}  // namespace

struct ZapHandler::Impl {
  Impl(zmq::context_t& context, std::set<std::string> keys)
      : socket(context, zmq::socket_type::rep), authorized(std::move(keys)) {}

  // Answers ZAP requests until `stop`.
  void Run();
  // Logs a refusal at warn, unless one was logged less than kRefusalLogEvery ago.
  void LogRefusal(const std::string& line);
  // Answers one request of `frames` (RFC 27: version, request id, domain, address, identity,
  // mechanism, credentials...).
  void Answer(const std::vector<zmq::message_t>& frames);

  zmq::socket_t socket;
  const std::set<std::string> authorized;
  std::atomic<bool> stop{false};
  std::thread thread;
  std::chrono::steady_clock::time_point last_logged;
  uint64_t not_logged = 0;  // refusals since last_logged
};

void ZapHandler::Impl::LogRefusal(const std::string& line) {
  const auto now = std::chrono::steady_clock::now();
  if (last_logged != std::chrono::steady_clock::time_point() &&
      now - last_logged < kRefusalLogEvery) {
    ++not_logged;
    return;
  }
  if (not_logged == 0) {
    spdlog::warn("{}", line);
  } else {
    spdlog::warn("{} ({} more refused since the last such line, not logged)", line, not_logged);
  }
  last_logged = now;
  not_logged = 0;
}

void ZapHandler::Impl::Answer(const std::vector<zmq::message_t>& frames) {
  std::string status = "400";
  std::string text = "malformed ZAP request";
  std::string user_id;
  if (frames.size() >= 6) {
    const std::string mechanism = frames[5].to_string();
    const std::string address = frames[3].to_string();
    if (mechanism == "CURVE" && frames.size() == 7 && frames[6].size() == 32) {
      std::array<char, 41> z85{};
      zmq_z85_encode(z85.data(), static_cast<const uint8_t*>(frames[6].data()), 32);
      const std::string key(z85.data());
      if (authorized.contains(key)) {
        status = "200";
        text = "OK";
        user_id = key;
        spdlog::debug("client key {} from {} admitted", key, address);
      } else {
        text = "client key not authorized";
        LogRefusal(
            fmt::format("refused a client from {}: its public key {} is not in --authorized-keys",
                        address, key));
      }
    } else {
      text = "only CURVE clients are admitted";
      LogRefusal(fmt::format("refused a {} client from {}: this server admits CURVE clients only",
                             mechanism, address));
    }
  }
  const std::string version = frames.empty() ? "1.0" : frames[0].to_string();
  const std::string request_id = frames.size() > 1 ? frames[1].to_string() : "";
  socket.send(zmq::buffer(version), zmq::send_flags::sndmore);
  socket.send(zmq::buffer(request_id), zmq::send_flags::sndmore);
  socket.send(zmq::buffer(status), zmq::send_flags::sndmore);
  socket.send(zmq::buffer(text), zmq::send_flags::sndmore);
  socket.send(zmq::buffer(user_id), zmq::send_flags::sndmore);
  socket.send(zmq::message_t(), zmq::send_flags::none);  // metadata: none
}

void ZapHandler::Impl::Run() {
  std::vector<zmq::message_t> frames;
  while (!stop.load(std::memory_order_relaxed)) {
    try {
      frames.clear();
      zmq::message_t part;
      if (!socket.recv(part)) continue;  // the poll timeout: look at the stop flag
      bool more = part.more();
      frames.push_back(std::move(part));
      while (more) {
        zmq::message_t next;
        (void)socket.recv(next);
        more = next.more();
        frames.push_back(std::move(next));
      }
      Answer(frames);
    } catch (const zmq::error_t& e) {
      if (e.num() == ETERM) return;
      if (e.num() != EINTR) spdlog::error("authentication handler error, continuing: {}", e.what());
    }
  }
}

ZapHandler::ZapHandler(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

ZapHandler::~ZapHandler() {
  impl_->stop.store(true);
  if (impl_->thread.joinable()) impl_->thread.join();
}

p2p::Result<std::unique_ptr<ZapHandler>> ZapHandler::Start(zmq::context_t& context,
                                                           std::set<std::string> authorized_keys) {
  auto impl = std::make_unique<Impl>(context, std::move(authorized_keys));
  try {
    impl->socket.set(zmq::sockopt::linger, 0);
    impl->socket.set(zmq::sockopt::rcvtimeo, kPollMs);
    impl->socket.bind(kZapEndpoint);
  } catch (const zmq::error_t& e) {
    return p2p::Unavailable(fmt::format(
        "cannot bind the authentication handler at {}: {} (one CURVE server per context)",
        kZapEndpoint, e.what()));
  }
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->Run(); });
  return std::unique_ptr<ZapHandler>(new ZapHandler(std::move(impl)));
}

}  // namespace pong::server
