#include "server/xpub_sink.h"

#include <spdlog/spdlog.h>

#include <zmq.hpp>

namespace pong::server {

bool XpubSink::Wants(std::string_view topic) {
  if (socket_ == nullptr || !any_.load(std::memory_order_relaxed)) return false;
  const p2p::MutexLock lock(mutex_);
  for (const std::string& t : topics_) {
    if (topic.starts_with(t)) return true;
  }
  return false;
}

void XpubSink::Publish(std::string_view topic, const pong::v1::StreamFrame& frame) {
  const p2p::MutexLock lock(mutex_);
  frame.SerializeToString(&buffer_);
  socket_->send(zmq::buffer(topic), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
  socket_->send(zmq::buffer(buffer_), zmq::send_flags::dontwait);
}

void XpubSink::ReadSubscriptions() {
  const p2p::MutexLock lock(mutex_);
  zmq::message_t msg;
  while (socket_->recv(msg, zmq::recv_flags::dontwait)) OnSubscription(msg);
  any_.store(!topics_.empty(), std::memory_order_relaxed);
}

void XpubSink::OnSubscription(const zmq::message_t& msg) {
  if (msg.empty()) return;
  const auto* data = static_cast<const char*>(msg.data());
  std::string topic(data + 1, msg.size() - 1);
  if (data[0] == 1) {
    spdlog::debug("stream subscriber for '{}'", topic);
    topics_.insert(std::move(topic));
  } else if (data[0] == 0) {
    topics_.erase(topic);
  }
}

}  // namespace pong::server
