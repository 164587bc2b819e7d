#include "server/reply_queues.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <new>
#include <utility>
#include <zmq.hpp>

namespace pong::server {
namespace {

// A counted message's buffer starts with its size, which ZeroMQ's free function is not told.
constexpr size_t kSizePrefix = sizeof(uint64_t);

void Release(WireAccount& account) {
  if (account.refs.fetch_sub(1, std::memory_order_acq_rel) == 1) delete &account;
}

// ZeroMQ's free function of a counted message: on the I/O thread once the message is written
// to its connection or dropped with it, or on the transport's thread when a send did not take it.
void FreeCounted(void* data, void* hint) {
  auto& account = *static_cast<WireAccount*>(hint);
  char* base = static_cast<char*>(data) - kSizePrefix;
  uint64_t size = 0;
  std::memcpy(&size, base, sizeof size);
  account.bytes.fetch_sub(size, std::memory_order_relaxed);
  account.total->fetch_sub(size, std::memory_order_relaxed);
  std::free(base);
  Release(account);
}

}  // namespace

void QueuedReply::Write(char* out) const {
  if (job == nullptr) {
    std::memcpy(out, payload.data(), payload.size());
  } else {
    job->response.SerializeWithCachedSizesToArray(reinterpret_cast<uint8_t*>(out));
  }
}

ReplyQueues::ReplyQueues(zmq::socket_t& router, WorldService& service, JobPool& jobs)
    : router_(router),
      service_(service),
      jobs_(jobs),
      wire_total_(std::make_shared<std::atomic<uint64_t>>(0)) {}

ReplyQueues::~ReplyQueues() {
  for (auto& [identity, account] : accounts_) Release(*account);
}

WireAccount& ReplyQueues::AccountOf(std::string_view identity) {
  auto it = accounts_.find(identity);
  if (it == accounts_.end()) {
    auto* account = new WireAccount;
    account->total = wire_total_;
    it = accounts_.emplace(std::string(identity), account).first;
  }
  return *it->second;
}

zmq::message_t ReplyQueues::Counted(WireAccount& account, size_t size, char*& data) {
  char* base = static_cast<char*>(std::malloc(kSizePrefix + size));
  if (base == nullptr) throw std::bad_alloc();
  const uint64_t counted = size;
  std::memcpy(base, &counted, sizeof counted);
  data = base + kSizePrefix;
  zmq::message_t message(data, size, &FreeCounted, &account);
  account.refs.fetch_add(1, std::memory_order_relaxed);
  account.bytes.fetch_add(size, std::memory_order_relaxed);
  account.total->fetch_add(size, std::memory_order_relaxed);
  return message;
}

void ReplyQueues::ForgetIdle() {
  for (auto it = accounts_.begin(); it != accounts_.end();) {
    // Only this thread adds references, so one left is the queues' own: nothing in ZeroMQ.
    if (it->second->refs.load(std::memory_order_acquire) == 1) {
      Release(*it->second);
      it = accounts_.erase(it);
    } else {
      ++it;
    }
  }
}

uint32_t ReplyQueues::MessagesInZmq(std::string_view identity) const {
  const auto it = accounts_.find(identity);
  return it == accounts_.end() ? 0 : it->second->refs.load(std::memory_order_relaxed) - 1;
}

uint64_t ReplyQueues::ClientBytes(std::string_view identity, const Backlog& backlog) const {
  uint64_t bytes = backlog.bytes + backlog.reserved;
  if (const auto it = accounts_.find(identity); it != accounts_.end()) {
    bytes += it->second->bytes.load(std::memory_order_relaxed);
  }
  return bytes;
}

Admission ReplyQueues::Admit(std::string_view identity, size_t& replies, uint64_t& bytes) const {
  const ServiceOptions& limits = service_.options();
  const Backlog* backlog = Find(identity);
  replies = backlog == nullptr ? 0 : backlog->answers;
  bytes = backlog == nullptr ? 0 : backlog->bytes + backlog->reserved;
  if (backlog != nullptr && backlog->refusal_bytes >= limits.max_queued_bytes) {
    return Admission::kDrop;
  }
  if (const auto it = accounts_.find(identity); it != accounts_.end()) {
    bytes += it->second->bytes.load(std::memory_order_relaxed);
  }
  // A client with nothing unread is served whatever the others hold: it adds one reply.
  // (ZeroMQ keeps the message it wrote last until it writes the next one.)
  const bool holds = replies > 0 || MessagesInZmq(identity) > 1;
  if (replies < limits.max_pipelined_requests && bytes < limits.max_queued_bytes &&
      (!holds || total_bytes() < limits.max_total_queued_bytes)) {
    return Admission::kServe;
  }
  return refusal_bytes_ >= limits.max_total_queued_bytes ? Admission::kDrop : Admission::kRefuse;
}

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
    char* data = nullptr;
    zmq::message_t payload = Counted(AccountOf(identity), response.ByteSizeLong(), data);
    response.SerializeWithCachedSizesToArray(reinterpret_cast<uint8_t*>(data));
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
    refusal_bytes_ += out_.size();
  } else {
    ++backlog.answers;
    Charge(backlog, out_.size());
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
      char* data = nullptr;
      zmq::message_t payload = Counted(AccountOf(identity), front.size(), data);
      front.Write(data);
      const SendResult sent = TrySend(identity, front.req_style, payload);
      if (sent == SendResult::kPipeFull) return;
      if (sent == SendResult::kClientGone) {
        spdlog::debug("dropping a reply for a client that is gone");
        service_.CountDropped();
      }
    }
    if (front.refusal) {
      backlog.refusal_bytes -= front.size();
      refusal_bytes_ -= front.size();
    } else {
      --backlog.answers;
      Credit(backlog, front.size());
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
