// Networked tests of the server's resource limits: the real pong-server binary on free loopback
// ports, driven by the client library and by raw ZeroMQ sockets for requests a client library
// would never send. Each limit must refuse cleanly, name itself, and leave the server serving.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "client/client.h"
#include "tests/support/server_process.h"

namespace {

using pong::client::Client;
using pong::testing::ServerProcess;

ServerProcess StartServer(const std::vector<std::string>& args = {}) {
  auto server = ServerProcess::Start(args);
  EXPECT_TRUE(server.ok()) << server.status().message();
  return std::move(server).value();
}

Client Connect(const ServerProcess& server) {
  pong::client::ClientOptions options;
  options.timeout_ms = 5000;
  auto client = Client::Connect(server.endpoint(), options);
  EXPECT_TRUE(client.ok()) << client.status().message();
  return std::move(client).value();
}

// A raw DEALER socket: sends requests as they are, returns parsed replies.
class RawPeer {
 public:
  explicit RawPeer(const std::string& endpoint) : socket_(context_, zmq::socket_type::dealer) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.connect(endpoint);
  }
  void Send(const pong::v1::Request& request) {
    socket_.send(zmq::buffer(request.SerializeAsString()), zmq::send_flags::none);
  }
  std::optional<pong::v1::Response> Receive(int timeout_ms = 5000) {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, std::chrono::milliseconds(timeout_ms));
    if (!(item.revents & ZMQ_POLLIN)) return std::nullopt;
    zmq::message_t msg;
    if (!socket_.recv(msg)) return std::nullopt;
    pong::v1::Response response;
    if (!response.ParseFromArray(msg.data(), static_cast<int>(msg.size()))) return std::nullopt;
    return response;
  }
  std::optional<pong::v1::Response> Call(const pong::v1::Request& request) {
    Send(request);
    return Receive();
  }

 private:
  zmq::context_t context_{1};
  zmq::socket_t socket_;
};

void ExpectError(const std::optional<pong::v1::Response>& reply, pong::v1::ErrorCode code,
                 const std::string& needle) {
  ASSERT_TRUE(reply.has_value()) << "no reply";
  ASSERT_TRUE(reply->has_error()) << "expected an error mentioning '" << needle << "'";
  EXPECT_EQ(reply->error().code(), code) << reply->error().message();
  EXPECT_NE(reply->error().message().find(needle), std::string::npos) << reply->error().message();
}

pong::v1::Request CreateRequest(double tick_rate_hz) {
  pong::v1::Request request;
  request.mutable_create_world()->set_seed(1);
  request.mutable_create_world()->set_tick_rate_hz(tick_rate_hz);
  return request;
}

TEST(ServerLimits, TickRatesWhosePeriodDoesNotFitAreRefusedNamingTheField) {
  auto server = StartServer();
  RawPeer peer(server.endpoint());
  for (const double rate :
       {1e-11, 1e-300, std::numeric_limits<double>::denorm_min(), 1e-4, -1.0, 1001.0,
        std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    SCOPED_TRACE(rate);
    auto reply = peer.Call(CreateRequest(rate));
    ExpectError(reply, pong::v1::ERROR_CODE_INVALID_ARGUMENT, "tick_rate_hz");
    if (reply && reply->has_error()) {
      EXPECT_NE(reply->error().message().find("[0.001, 1000]"), std::string::npos)
          << "the error gives the accepted range: " << reply->error().message();
    }
  }
  auto client = Connect(server);
  auto list = client.ListWorlds();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->worlds_size(), 0);
}

TEST(ServerLimits, TheSlowestAcceptedTickRateDoesNotSpin) {
  auto server = StartServer();
  auto client = Connect(server);
  auto spec = client.CreateWorld({}, 1, pong::v1::FRAME_ENCODING_PACKED_BITS, 1e-3);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto list = client.ListWorlds();
  ASSERT_TRUE(list.ok());
  // One tick is due at creation; the next only after 1000 s.
  EXPECT_LE(list->steps(), 1u);
}

TEST(ServerLimits, ExtremeConfigIntegersAreRefusedNamingTheField) {
  auto server = StartServer();
  RawPeer peer(server.endpoint());
  using Setter = void (pong::v1::WorldConfig::*)(uint32_t);
  const std::pair<const char*, Setter> fields[] = {
      {"width", &pong::v1::WorldConfig::set_width},
      {"height", &pong::v1::WorldConfig::set_height},
      {"wall_thickness", &pong::v1::WorldConfig::set_wall_thickness},
      {"paddle_width", &pong::v1::WorldConfig::set_paddle_width},
      {"paddle_height", &pong::v1::WorldConfig::set_paddle_height},
      {"paddle_margin", &pong::v1::WorldConfig::set_paddle_margin},
      {"paddle_speed", &pong::v1::WorldConfig::set_paddle_speed},
      {"puck_size", &pong::v1::WorldConfig::set_puck_size},
      {"max_steps", &pong::v1::WorldConfig::set_max_steps},
  };
  for (const auto& [name, set] : fields) {
    for (const uint32_t value :
         {uint32_t{0x7fffffff}, uint32_t{0x80000000}, uint32_t{0xffffffff}, uint32_t{0x40000000}}) {
      SCOPED_TRACE(std::string(name) + " = " + std::to_string(value));
      pong::v1::Request request = CreateRequest(0);
      (request.mutable_create_world()->mutable_config()->*set)(value);
      ExpectError(peer.Call(request), pong::v1::ERROR_CODE_INVALID_ARGUMENT, name);
    }
  }
  auto client = Connect(server);
  EXPECT_TRUE(client.CreateWorld({}, 1).ok()) << "the server still serves";
}

}  // namespace
