// The client's reader of serialized replies (client/src/response_parser.h): whatever came
// before, each reply reads as ParseFromArray reads it, while the observations and frames of
// the step path's replies (Step and Batch) are kept from one reply to the next.

#include "client/src/response_parser.h"

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

namespace {

using pong::client::ResponseParser;
using pong::v1::Response;

void SetObservation(pong::v1::Observation& o, uint64_t world, uint32_t step, char fill) {
  o.set_world_id(world);
  o.set_step(step);
  o.set_reward(step % 2 == 0 ? 1.0 : 0.0);
  pong::v1::Frame& frame = *o.mutable_frame();
  frame.set_width(300);
  frame.set_height(200);
  frame.set_encoding(pong::v1::FRAME_ENCODING_PACKED_BITS);
  frame.set_data(std::string(7500, fill));
}

std::string ObservationReply(uint64_t id, uint32_t step) {
  Response r;
  r.set_request_id(id);
  SetObservation(*r.mutable_observation(), 7, step, static_cast<char>('a' + step % 26));
  return r.SerializeAsString();
}

// A batch reply of `items` results; every third one is an error.
std::string BatchReply(uint64_t id, int items, uint32_t step) {
  Response r;
  r.set_request_id(id);
  auto* batch = r.mutable_batch();
  for (int i = 0; i < items; ++i) {
    auto* result = batch->add_results();
    if (i % 3 == 2) {
      result->mutable_error()->set_code(pong::v1::ERROR_CODE_NOT_FOUND);
      result->mutable_error()->set_message("no world " + std::to_string(i));
    } else {
      SetObservation(*result->mutable_observation(), static_cast<uint64_t>(i), step,
                     static_cast<char>('A' + (i + step) % 26));
    }
  }
  return r.SerializeAsString();
}

std::string ErrorReply(uint64_t id) {
  Response r;
  r.set_request_id(id);
  r.mutable_error()->set_code(pong::v1::ERROR_CODE_INVALID_ARGUMENT);
  r.mutable_error()->set_message("bad");
  return r.SerializeAsString();
}

TEST(ResponseParser, EveryReplyReadsAsParseFromArrayReadsIt) {
  Response handshake;
  handshake.set_request_id(1);
  handshake.mutable_handshake()->set_server_name("pong-server");
  const std::vector<std::string> replies = {
      handshake.SerializeAsString(),
      ObservationReply(2, 1),
      ObservationReply(3, 2),
      BatchReply(4, 5, 3),
      BatchReply(5, 5, 4),
      BatchReply(6, 2, 5),
      BatchReply(7, 7, 6),
      ErrorReply(8),
      BatchReply(9, 4, 7),
      ObservationReply(10, 8),
      BatchReply(11, 0, 9),
      BatchReply(12, 3, 10),
      // Two batch fields on the wire merge (their results add up), as protobuf reads them.
      BatchReply(13, 2, 11) + BatchReply(13, 4, 12),
      // Another kind after the batch: the reply holds the last one.
      BatchReply(14, 3, 13) + ErrorReply(14),
  };
  ResponseParser parser;
  Response kept;
  for (size_t i = 0; i < replies.size(); ++i) {
    Response expected;
    ASSERT_TRUE(expected.ParseFromString(replies[i]));
    ASSERT_TRUE(parser.Parse(replies[i], kept)) << "reply " << i;
    EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(kept, expected))
        << "reply " << i << "\nread:\n"
        << kept.ShortDebugString().substr(0, 400) << "\nexpected:\n"
        << expected.ShortDebugString().substr(0, 400);
  }
}

TEST(ResponseParser, KeepsTheObservationsOfStepAndBatchReplies) {
  ResponseParser parser;
  Response kept;
  ASSERT_TRUE(parser.Parse(ObservationReply(1, 1), kept));
  const pong::v1::Observation* observation = &kept.observation();
  const pong::v1::Frame* frame = &kept.observation().frame();
  ASSERT_TRUE(parser.Parse(ObservationReply(2, 2), kept));
  EXPECT_EQ(&kept.observation(), observation);
  EXPECT_EQ(&kept.observation().frame(), frame);
  EXPECT_EQ(kept.observation().step(), 2u);

  ASSERT_TRUE(parser.Parse(BatchReply(3, 4, 3), kept));
  std::vector<const pong::v1::Frame*> frames;
  for (const auto& result : kept.batch().results()) frames.push_back(&result.observation().frame());
  // A smaller batch, then one as large again: the results dropped between keep their frames.
  ASSERT_TRUE(parser.Parse(BatchReply(4, 2, 4), kept));
  ASSERT_TRUE(parser.Parse(BatchReply(5, 4, 5), kept));
  ASSERT_EQ(kept.batch().results_size(), 4);
  std::vector<const pong::v1::Frame*> again;
  for (const auto& result : kept.batch().results()) again.push_back(&result.observation().frame());
  std::sort(frames.begin(), frames.end());
  std::sort(again.begin(), again.end());
  EXPECT_EQ(again, frames);
  EXPECT_EQ(kept.batch().results(3).observation().step(), 5u);
}

TEST(ResponseParser, BytesThatAreNoResponseAreRefused) {
  ResponseParser parser;
  Response kept;
  EXPECT_FALSE(parser.Parse(std::string("\xff\xff\xff", 3), kept));
  ASSERT_TRUE(parser.Parse(BatchReply(1, 2, 1), kept));
  std::string truncated = BatchReply(2, 2, 2);
  truncated.resize(truncated.size() - 10);
  EXPECT_FALSE(parser.Parse(truncated, kept));
  ASSERT_TRUE(parser.Parse(BatchReply(3, 2, 3), kept));
  EXPECT_EQ(kept.request_id(), 3u);
}

}  // namespace
