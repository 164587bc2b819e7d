#include "client/src/response_parser.h"

#include "client/src/wire_reader.h"
#include "pong/client/frame_decoding.h"

namespace pong::client {
namespace {

using pong::v1::BatchReply;
using pong::v1::Response;

// Whether field `number` of a Response belongs to its `result` oneof.
bool IsResultField(uint32_t number) {
  switch (number) {
    case Response::kErrorFieldNumber:
    case Response::kHandshakeFieldNumber:
    case Response::kCreateWorldFieldNumber:
    case Response::kObservationFieldNumber:
    case Response::kCloseWorldFieldNumber:
    case Response::kListWorldsFieldNumber:
    case Response::kGroundTruthFieldNumber:
    case Response::kBatchFieldNumber:
      return true;
    default:
      return false;
  }
}

// The field of the `result` oneof the serialized Response `bytes` ends up holding (the last on
// the wire); 0 when none or when the bytes are not valid wire format.
uint32_t ResultField(std::string_view bytes) {
  WireReader reader(bytes);
  WireReader::Field field;
  uint32_t result = 0;
  while (reader.Next(field)) {
    if (field.length_delimited && IsResultField(field.number)) result = field.number;
  }
  return reader.failed() ? 0 : result;
}

// Merges the serialized message `bytes` into `message`, as a repeated occurrence of a message
// field on the wire is merged.
template <class Message>
bool MergeBytes(std::string_view bytes, Message& message) {
  return message.template ParseFrom<Message::kMerge>(
      google::protobuf::StringPiece(bytes.data(), bytes.size()));
}

}  // namespace

bool ResponseParser::Parse(std::string_view bytes, Response& response) {
  const uint32_t result = ResultField(bytes);
  if (result == Response::kObservationFieldNumber && response.has_observation()) {
    pong::v1::Observation* observation = response.release_observation();
    ClearKeepingFrame(*observation);
    response.Clear();
    response.set_allocated_observation(observation);
    return MergeBytes(bytes, response);
  }
  if (result == Response::kBatchFieldNumber && response.has_batch()) {
    return ParseBatch(bytes, response);
  }
  return response.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()));
}

bool ResponseParser::ParseBatch(std::string_view bytes, Response& response) {
  BatchReply* batch = response.release_batch();
  response.Clear();
  response.set_allocated_batch(batch);
  int count = 0;
  WireReader reader(bytes);
  WireReader::Field field;
  while (reader.Next(field)) {
    if (field.number == Response::kRequestIdFieldNumber && !field.length_delimited) {
      response.set_request_id(field.varint);
    } else if (field.number == Response::kBatchFieldNumber && field.length_delimited) {
      if (!ParseResults(field.bytes, *batch, count)) return false;
    } else if (field.length_delimited && IsResultField(field.number)) {
      // Another kind of the oneof: a batch after it starts afresh.
      count = 0;
    }
  }
  Trim(*batch, count);
  return !reader.failed();
}

bool ResponseParser::ParseResults(std::string_view bytes, BatchReply& reply, int& count) {
  WireReader reader(bytes);
  WireReader::Field field;
  while (reader.Next(field)) {
    if (field.number != BatchReply::kResultsFieldNumber || !field.length_delimited) continue;
    v1::BatchResult* result =
        count < reply.results_size() ? reply.mutable_results(count) : reply.add_results();
    if (!ParseResult(field.bytes, *result)) return false;
    ++count;
  }
  return !reader.failed();
}

bool ResponseParser::ParseResult(std::string_view bytes, v1::BatchResult& result) {
  if (result.has_observation()) spare_.emplace_back(result.release_observation());
  result.Clear();
  WireReader reader(bytes);
  WireReader::Field field;
  while (reader.Next(field)) {
    if (!field.length_delimited) continue;
    if (field.number == v1::BatchResult::kErrorFieldNumber) {
      if (result.has_observation()) spare_.emplace_back(result.release_observation());
      if (!MergeBytes(field.bytes, *result.mutable_error())) return false;
    } else if (field.number == v1::BatchResult::kObservationFieldNumber) {
      if (!result.has_observation()) result.set_allocated_observation(SpareObservation());
      if (!MergeBytes(field.bytes, *result.mutable_observation())) return false;
    }
  }
  return !reader.failed();
}

void ResponseParser::Trim(BatchReply& reply, int count) {
  while (reply.results_size() > count) {
    v1::BatchResult& last = *reply.mutable_results(reply.results_size() - 1);
    if (last.has_observation()) spare_.emplace_back(last.release_observation());
    reply.mutable_results()->RemoveLast();
  }
}

pong::v1::Observation* ResponseParser::SpareObservation() {
  if (spare_.empty()) return new pong::v1::Observation();
  pong::v1::Observation* observation = spare_.back().release();
  spare_.pop_back();
  ClearKeepingFrame(*observation);
  return observation;
}

}  // namespace pong::client
