// bootstrap-agent's --frames: what each choice stands for on the embedded server and on a real
// pong-server (auto: ROW_DELTA where the handshake lists it, else ROW_RUNS), and a run with
// --frames row-delta against that server.

#include <string>

#include <gtest/gtest.h>

#include "agent/cli/server_pool.h"
#include "tests/support/test_client.h"
#include "tests/support/tool_run.h"

namespace {

using bootstrap::cli::FramesChoice;
using bootstrap::cli::ServerPool;

TEST(Frames, AutoIsPackedEmbeddedAndRowDeltaWhereTheServerListsIt) {
  auto embedded = ServerPool::Open({});
  ASSERT_TRUE(embedded.ok()) << embedded.status().message();
  EXPECT_EQ(embedded->Encoding(FramesChoice::kAuto), pong::v1::FRAME_ENCODING_PACKED_BITS);

  auto server = pong::testing::StartServer();
  auto pool = ServerPool::Open({server.endpoint()});
  ASSERT_TRUE(pool.ok()) << pool.status().message();
  auto client = pool->Connect(0, "frames_test");
  ASSERT_TRUE(client.ok()) << client.status().message();
  const pong::v1::HandshakeReply& hello = client->server_info();
  EXPECT_EQ(pool->Encoding(FramesChoice::kAuto, &hello), pong::v1::FRAME_ENCODING_ROW_DELTA);
  // A server that does not list it (an older one): row runs.
  pong::v1::HandshakeReply older = hello;
  older.clear_encodings();
  older.add_encodings(pong::v1::FRAME_ENCODING_PACKED_BITS);
  older.add_encodings(pong::v1::FRAME_ENCODING_ROW_RUNS);
  EXPECT_EQ(pool->Encoding(FramesChoice::kAuto, &older), pong::v1::FRAME_ENCODING_ROW_RUNS);
  EXPECT_EQ(pool->Encoding(FramesChoice::kAuto), pong::v1::FRAME_ENCODING_ROW_RUNS);
  // The explicit choices stand for themselves.
  EXPECT_EQ(pool->Encoding(FramesChoice::kRowDelta, &older), pong::v1::FRAME_ENCODING_ROW_DELTA);
  EXPECT_EQ(pool->Encoding(FramesChoice::kRowRuns, &hello), pong::v1::FRAME_ENCODING_ROW_RUNS);
  EXPECT_EQ(pool->Encoding(FramesChoice::kPacked, &hello), pong::v1::FRAME_ENCODING_PACKED_BITS);
}

TEST(Frames, ARowDeltaTrainingRunPlaysAsAPackedOne) {
  auto server = pong::testing::StartServer();
  const auto train = [&](const std::string& frames) {
    return pong::testing::RunTool(std::string(BOOTSTRAP_AGENT_BINARY) +
                                  " train --agent full --episodes 2 --seed 3 --server " +
                                  server.endpoint() + " --frames " + frames + " 2>&1");
  };
  const auto packed = train("packed");
  const auto delta = train("row-delta");
  ASSERT_EQ(packed.exit_status, 0) << packed.output;
  ASSERT_EQ(delta.exit_status, 0) << delta.output;
  EXPECT_EQ(delta.output, packed.output);
}

TEST(Frames, AnUnknownChoiceNamesTheValidOnes) {
  const auto run =
      pong::testing::RunTool(std::string(BOOTSTRAP_AGENT_BINARY) + " train --frames deltas 2>&1");
  EXPECT_NE(run.exit_status, 0);
  EXPECT_NE(run.output.find("--frames"), std::string::npos) << run.output;
}

}  // namespace
