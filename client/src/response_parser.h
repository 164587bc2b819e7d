#pragma once

// ResponseParser: reads a serialized pong.v1.Response (the bytes of a ZeroMQ reply) into a
// kept Response message, internal to pong::client. The message is what ParseFromArray would
// give (unknown fields aside), but the storage of the step path's replies is kept: an
// Observation reply after another one is read into the previous reply's observation and
// frame, a Batch reply after another one into the previous batch's results, their
// observations and frames. ParseFromArray clears the message first, and proto3's Clear
// deletes a oneof's message, so each reply would allocate every observation and frame again.
// Not thread-safe.

#include <memory>
#include <string_view>
#include <vector>

#include "pong/v1/pong.pb.h"

namespace pong::client {

class ResponseParser {
 public:
  // Reads `bytes` into `response`; false, with `response` unspecified, when they are not a
  // valid Response.
  bool Parse(std::string_view bytes, pong::v1::Response& response);

 private:
  bool ParseBatch(std::string_view bytes, pong::v1::Response& response);
  // Reads the results of the serialized BatchReply `bytes` into reply's results from
  // index `count` on, advancing `count` past them.
  bool ParseResults(std::string_view bytes, pong::v1::BatchReply& reply, int& count);
  bool ParseResult(std::string_view bytes, pong::v1::BatchResult& result);
  // Drops the results from index `count` on, keeping their observations for later ones.
  void Trim(pong::v1::BatchReply& reply, int count);
  // The observation for a new result: a kept one (cleared, its frame's buffer kept) or new.
  pong::v1::Observation* SpareObservation();

  std::vector<std::unique_ptr<pong::v1::Observation>> spare_;  // of results dropped since
};

}  // namespace pong::client
