#include "bench/bare_driver.h"

#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <vector>

#include "bench/echo_server.h"

namespace pong::bench {
namespace {

constexpr int kTimeoutMs = 5000;

// The next reply into `reply`, spinning for up to `spin` first; false after the timeout.
bool Receive(zmq::socket_t& dealer, zmq::message_t& reply, std::chrono::microseconds spin) {
  if (spin.count() > 0) {
    const Clock::time_point until = Clock::now() + spin;
    do {
      if (dealer.recv(reply, zmq::recv_flags::dontwait)) return true;
    } while (Clock::now() < until);
  }
  return dealer.recv(reply).has_value();
}

}  // namespace

p2p::Result<RowFigures> RunBareRow(zmq::context_t* shared, const std::string& endpoint,
                                   const RowShape& shape, const PayloadSizes& sizes,
                                   const RowTiming& timing, int busy_poll_us, pid_t server_pid) {
  std::optional<zmq::context_t> own;
  if (shared == nullptr) own.emplace(1);
  zmq::socket_t dealer(shared != nullptr ? *shared : *own, zmq::socket_type::dealer);
  dealer.set(zmq::sockopt::linger, 0);
  dealer.set(zmq::sockopt::rcvtimeo, kTimeoutMs);
  dealer.connect(endpoint);

  std::vector<uint8_t> request(std::max<uint32_t>(4, sizes.request_bytes));
  EchoServer::WriteRequest(sizes.reply_bytes, request);
  const auto no_reply = [&] {
    return p2p::Unavailable(fmt::format("the bare echo server at {} did not answer within {} ms",
                                        endpoint, kTimeoutMs));
  };
  zmq::message_t reply;
  const std::chrono::microseconds spin(busy_poll_us);
  const int in_flight = shape.mode == Mode::kPipelined ? shape.k : 1;
  std::vector<Clock::time_point> sent(static_cast<size_t>(in_flight));
  for (auto& t : sent) {
    t = Clock::now();
    dealer.send(zmq::buffer(request), zmq::send_flags::none);
  }
  RoundTripLog log(timing, server_pid);
  for (size_t i = 0; log.running(); i = (i + 1) % sent.size()) {
    if (!Receive(dealer, reply, spin)) return no_reply();
    log.Add(sent[i], shape.items_per_round_trip());
    sent[i] = Clock::now();
    dealer.send(zmq::buffer(request), zmq::send_flags::none);
  }
  for (size_t i = 0; i < sent.size(); ++i) {
    if (!Receive(dealer, reply, spin)) return no_reply();
  }
  return log.Figures();
}

}  // namespace pong::bench
