#include "server/reply_queues.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <iterator>
#include <utility>
#include <zmq.hpp>

namespace pong::server {

bool ReplyQueues::AnyReady() const {
  return std::any_of(backlogs_.begin(), backlogs_.end(), [](const auto& b) {
    return !b.second.replies.empty() && b.second.replies.front().ready();
  });
}

const Backlog* ReplyQueues::Find(std::string_view identity) const {
  if (backlogs_.empty()) return nullptr;
  const auto it = backlogs_.find(identity);
  return it == backlogs_.end() ? nullptr : &it->second;
}

Backlog& ReplyQueues::Open(std::string_view identity) {
  auto it = backlogs_.find(identity);
  if (it == backlogs_.end()) it = backlogs_.emplace(std::string(identity), Backlog{}).first;
  return it->second;
}

ReplyQueues::SendResult ReplyQueues::TrySend(std::string_view identity, bool req_style,
                                             zmq::message_t& payload) {
  try {
    if (!router_.send(zmq::buffer(identity),
                      zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
      return SendResult::kPipeFull;
    }
  } catch (const zmq::error_t& e) {
    if (e.num() != EHOSTUNREACH) throw;
    return SendResult::kClientGone;
  }
  // Once the identity frame is accepted the rest of the message is too.
  if (req_style) router_.send(zmq::message_t(), zmq::send_flags::sndmore);
  router_.send(payload, zmq::send_flags::dontwait);
  return SendResult::kSent;
}

void ReplyQueues::Send(std::string_view identity, bool req_style,
                       const pong::v1::Response& response, bool refusal) {
  auto queued = backlogs_.find(identity);
  if (queued == backlogs_.end()) {
    // Serialized straight into the message ZeroMQ sends, which takes it without a copy.
    zmq::message_t payload(response.ByteSizeLong());
    response.SerializeWithCachedSizesToArray(payload.data<uint8_t>());
    const SendResult sent = TrySend(identity, req_style, payload);
    if (sent == SendResult::kSent) return;
    if (sent == SendResult::kClientGone) {
      service_.CountDropped();  // the client left before its reply
      return;
    }
    out_.assign(payload.data<char>(), payload.size());
    queued = backlogs_.emplace(std::string(identity), Backlog{}).first;
  } else {
    response.SerializeToString(&out_);
  }
  Backlog& backlog = queued->second;
  if (refusal) {
    backlog.refusal_bytes += out_.size();
  } else {
    ++backlog.answers;
    backlog.bytes += out_.size();
  }
  backlog.replies.push_back(QueuedReply{req_style, refusal, out_, nullptr});
}

void ReplyQueues::Flush(const std::string& identity, Backlog& backlog) {
  while (!backlog.replies.empty() && backlog.replies.front().ready()) {
    QueuedReply& front = backlog.replies.front();
    if (backlog.stale > 0) {
      --backlog.stale;
      service_.CountDropped();
    } else {
      zmq::message_t payload(front.bytes().data(), front.bytes().size());
      const SendResult sent = TrySend(identity, front.req_style, payload);
      if (sent == SendResult::kPipeFull) return;
      if (sent == SendResult::kClientGone) {
        spdlog::debug("dropping a reply for a client that is gone");
        service_.CountDropped();
      }
    }
    if (front.refusal) {
      backlog.refusal_bytes -= front.bytes().size();
    } else {
      --backlog.answers;
      backlog.bytes -= front.bytes().size();
    }
    if (front.job != nullptr) jobs_.Recycle(std::move(front.job));
    backlog.replies.pop_front();
  }
}

void ReplyQueues::Flush(std::string_view identity) {
  const auto it = backlogs_.find(identity);
  if (it == backlogs_.end()) return;
  Flush(it->first, it->second);
  if (it->second.replies.empty()) backlogs_.erase(it);
}

void ReplyQueues::Drop(std::string_view identity) {
  const auto it = backlogs_.find(identity);
  if (it == backlogs_.end()) return;
  it->second.stale = it->second.replies.size();
  Flush(it->first, it->second);
  if (it->second.replies.empty()) backlogs_.erase(it);
}

void ReplyQueues::FlushAll() {
  for (auto it = backlogs_.begin(); it != backlogs_.end();) {
    Flush(it->first, it->second);
    it = it->second.replies.empty() ? backlogs_.erase(it) : std::next(it);
  }
}

}  // namespace pong::server
