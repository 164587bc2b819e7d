#pragma once

// BatchCodec: the wire side of Client's batches, internal to pong::client. It writes
// BatchItems into a reused Batch request and reads a batch reply (bytes off a socket, or the
// message of an in-process server) into BatchResults. Bytes are read with its own parser
// (client/src/wire_reader.h) into per-item Observation messages it keeps, each parsed into its
// kept frame: protobuf's parser would first clear the reply's oneofs and each observation's
// frame, freeing every item's observation and frame buffer, so a batch of K items would
// allocate K times per reply.

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "pong/client/batch.h"
#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

class BatchCodec {
 public:
  // The top-level fields of a serialized Response.
  struct Reply {
    uint64_t request_id = 0;  // 0 when absent (the server could not parse the request)
    bool has_error = false;
    bool has_batch = false;
    std::string_view error;  // a serialized Error, when has_error
    std::string_view batch;  // a serialized BatchReply, when has_batch
  };

  // Writes `items` into `request` as its Batch, overwriting the previous batch's items in place.
  static void Encode(std::span<const BatchItem> items, pong::v1::Request& request);

  // Splits a serialized Response into `reply`; false when it is not valid wire format.
  static bool Split(std::string_view bytes, Reply& reply);

  // Reads the serialized BatchReply `batch`, which must hold `items` results, into `results`
  // (resized to `items`). Each result is its item's error or its decoded observation; the
  // Status fails (kDataLoss) only when the reply itself is malformed or has another number of
  // results.
  p2p::Status Decode(std::string_view batch, size_t items, std::vector<BatchResult>& results);

  // The same from a BatchReply message (an in-process server's reply): each observation's
  // frame is taken without a copy (Observation::Take), leaving `batch` the previous buffers.
  static p2p::Status Take(pong::v1::BatchReply& batch, size_t items,
                          std::vector<BatchResult>& results);

  // The Status of a serialized Error: the server's code and message (pong/client/server_error.h).
  p2p::Status ErrorStatus(std::string_view error);

 private:
  // Reads one serialized BatchResult into `result`, through `wire`.
  void DecodeResult(std::string_view bytes, size_t index, pong::v1::Observation& wire,
                    BatchResult& result);

  std::vector<pong::v1::Observation> wire_;  // one per item, kept across replies
  pong::v1::Error error_;
};

}  // namespace pong::client
