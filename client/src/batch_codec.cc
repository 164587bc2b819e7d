#include "client/src/batch_codec.h"

#include <fmt/format.h>

#include "client/src/wire_reader.h"
#include "pong/client/frame_decoding.h"
#include "pong/client/server_error.h"

namespace pong::client {
namespace {

// Field numbers of pong.v1 (proto/pong/v1/pong.proto) read here.
constexpr uint32_t kResponseRequestId = pong::v1::Response::kRequestIdFieldNumber;
constexpr uint32_t kResponseError = pong::v1::Response::kErrorFieldNumber;
constexpr uint32_t kResponseBatch = pong::v1::Response::kBatchFieldNumber;
constexpr uint32_t kBatchReplyResults = pong::v1::BatchReply::kResultsFieldNumber;
constexpr uint32_t kResultError = pong::v1::BatchResult::kErrorFieldNumber;
constexpr uint32_t kResultObservation = pong::v1::BatchResult::kObservationFieldNumber;

p2p::Status Malformed(std::string what) {
  return {p2p::StatusCode::kDataLoss, fmt::format("batch reply is malformed: {}", what)};
}

}  // namespace

void BatchCodec::Encode(std::span<const BatchItem> items, pong::v1::Request& request) {
  auto* wire = request.mutable_batch()->mutable_items();
  const int n = static_cast<int>(items.size());
  while (wire->size() > n) wire->RemoveLast();
  while (wire->size() < n) wire->Add();
  for (int i = 0; i < n; ++i) {
    const BatchItem& item = items[static_cast<size_t>(i)];
    pong::v1::BatchItem& out = (*wire)[i];
    if (item.kind == BatchItem::Kind::kStep) {
      auto* step = out.mutable_step();
      step->set_world_id(item.world_id);
      step->set_action(static_cast<pong::v1::Action>(static_cast<int>(item.action) + 1));
    } else {
      auto* reset = out.mutable_reset();
      reset->set_world_id(item.world_id);
      if (item.seed) {
        reset->set_seed(*item.seed);
      } else {
        reset->clear_seed();
      }
    }
  }
}

bool BatchCodec::Split(std::string_view bytes, Reply& reply) {
  reply = Reply{};
  WireReader reader(bytes);
  WireReader::Field field;
  while (reader.Next(field)) {
    if (field.number == kResponseRequestId && !field.length_delimited) {
      reply.request_id = field.varint;
    } else if (field.number == kResponseError && field.length_delimited) {
      reply.has_error = true;
      reply.error = field.bytes;
    } else if (field.number == kResponseBatch && field.length_delimited) {
      reply.has_batch = true;
      reply.batch = field.bytes;
    } else if (field.number >= pong::v1::Response::kHandshakeFieldNumber &&
               field.number < kResponseBatch) {
      // Another kind of the result oneof: it holds the last one on the wire.
      reply.has_error = reply.has_batch = false;
    }
  }
  return !reader.failed();
}

p2p::Status BatchCodec::Decode(std::string_view batch, size_t items,
                               std::vector<BatchResult>& results) {
  results.resize(items);
  if (wire_.size() < items) wire_.resize(items);
  WireReader reader(batch);
  WireReader::Field field;
  size_t count = 0;
  while (reader.Next(field)) {
    if (field.number != kBatchReplyResults || !field.length_delimited) continue;
    if (count == items) return Malformed(fmt::format("more results than the {} items", items));
    DecodeResult(field.bytes, count, wire_[count], results[count]);
    ++count;
  }
  if (reader.failed()) return Malformed("not valid protobuf wire format");
  if (count != items) {
    return Malformed(fmt::format("{} results for {} items", count, items));
  }
  return p2p::Status::Ok();
}

p2p::Status BatchCodec::Take(pong::v1::BatchReply& batch, size_t items,
                             std::vector<BatchResult>& results) {
  if (static_cast<size_t>(batch.results_size()) != items) {
    return Malformed(fmt::format("{} results for {} items", batch.results_size(), items));
  }
  results.resize(items);
  for (size_t i = 0; i < items; ++i) {
    pong::v1::BatchResult& wire = *batch.mutable_results(static_cast<int>(i));
    BatchResult& result = results[i];
    if (wire.has_error()) {
      result.status = StatusFromError(wire.error());
    } else if (wire.has_observation()) {
      result.status = result.observation.Take(*wire.mutable_observation());
    } else {
      result.status =
          Malformed(fmt::format("result {} holds neither an error nor an observation", i));
    }
  }
  return p2p::Status::Ok();
}

p2p::Status BatchCodec::ErrorStatus(std::string_view error) {
  if (!error_.ParseFromArray(error.data(), static_cast<int>(error.size()))) {
    return Malformed("an error that does not parse");
  }
  return StatusFromError(error_);
}

void BatchCodec::DecodeResult(std::string_view bytes, size_t index, pong::v1::Observation& wire,
                              BatchResult& result) {
  WireReader reader(bytes);
  WireReader::Field field;
  bool answered = false;
  while (reader.Next(field)) {
    if (!field.length_delimited) continue;
    if (field.number == kResultError) {
      result.status = ErrorStatus(field.bytes);
      answered = true;
    } else if (field.number == kResultObservation) {
      if (ParseObservationKeepingFrame(field.bytes, wire)) {
        result.status = result.observation.Take(wire);
      } else {
        result.status =
            Malformed(fmt::format("result {} holds an observation that does not parse", index));
      }
      answered = true;
    }
  }
  if (reader.failed()) {
    result.status = Malformed(fmt::format("result {} is not valid protobuf wire format", index));
  } else if (!answered) {
    result.status =
        Malformed(fmt::format("result {} holds neither an error nor an observation", index));
  }
}

}  // namespace pong::client
