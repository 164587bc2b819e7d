// pong-web's parts without a network: a viewer's bounded queue, the page's commands, --listen,
// the frame message the page decodes and an experiment's directory read as it grows
// (docs/WEB.md).

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "tests/support/temp_path.h"
#include "web/experiment_watcher.h"
#include "web/frame_message.h"
#include "web/listen_address.h"
#include "web/viewer_command.h"
#include "web/viewer_queue.h"

namespace pong::web {
namespace {

OutgoingMessage Frame(const std::string& name) {
  return {std::make_shared<const std::string>(name), false, true};
}

TEST(ViewerQueue, KeepsTheNewestFramesAndCountsTheDropped) {
  ViewerQueue queue(3);
  EXPECT_TRUE(queue.Push(Frame("1"))) << "the first message starts the writer";
  for (const char* name : {"2", "3", "4", "5"}) EXPECT_FALSE(queue.Push(Frame(name)));
  EXPECT_EQ(queue.dropped(), 2u);
  for (const char* name : {"3", "4", "5"}) EXPECT_EQ(*queue.Pop()->bytes, name);
  EXPECT_FALSE(queue.Pop().has_value());
  EXPECT_TRUE(queue.Push(Frame("6"))) << "an idle writer is started again";
  EXPECT_EQ(queue.popped(), 3u);
}

TEST(ViewerQueue, NeverDropsReplies) {
  ViewerQueue queue(1);
  ASSERT_TRUE(queue.Push({std::make_shared<const std::string>("error"), true, false}));
  queue.Push(Frame("a"));
  queue.Push(Frame("b"));
  EXPECT_EQ(queue.dropped(), 1u);
  EXPECT_EQ(*queue.Pop()->bytes, "error");
  EXPECT_EQ(*queue.Pop()->bytes, "b");
}

TEST(ViewerQueue, AcceptsNothingAfterCloseButDrainsWhatItHolds) {
  ViewerQueue queue(4);
  ASSERT_TRUE(queue.Push(Frame("a")));
  queue.Close();
  EXPECT_FALSE(queue.Push(Frame("b")));
  EXPECT_EQ(*queue.Pop()->bytes, "a");
  EXPECT_FALSE(queue.Pop().has_value());
}

OutgoingMessage FrameOf(uint64_t world, const std::string& name) {
  return {std::make_shared<const std::string>(name), false, true, {0, world}};
}

TEST(ViewerQueue, AWindowHoldsFramesBackUntilTheyAreAcknowledged) {
  ViewerQueue queue(8);
  EXPECT_FALSE(queue.SetWindow(2)) << "nothing queued: the writer stays idle";
  ASSERT_TRUE(queue.Push(FrameOf(1, "a")));
  EXPECT_FALSE(queue.Push(FrameOf(2, "b")));
  EXPECT_FALSE(queue.Push(FrameOf(3, "c")));
  EXPECT_EQ(*queue.Pop()->bytes, "a");
  EXPECT_EQ(*queue.Pop()->bytes, "b");
  EXPECT_FALSE(queue.Pop().has_value()) << "two frames in flight: the third waits";
  EXPECT_EQ(queue.in_flight(), 2u);
  EXPECT_FALSE(queue.Push(FrameOf(4, "d"))) << "a held frame does not wake the writer";
  ASSERT_TRUE(queue.Push({std::make_shared<const std::string>("ok"), true, false}))
      << "a reply is not held";
  EXPECT_EQ(*queue.Pop()->bytes, "ok");
  EXPECT_FALSE(queue.Pop().has_value());
  auto start = queue.Ack(1);
  ASSERT_TRUE(start.ok());
  EXPECT_TRUE(*start) << "an ack that opens the window wakes the writer";
  EXPECT_EQ(*queue.Pop()->bytes, "c");
  EXPECT_FALSE(queue.Pop().has_value());
  EXPECT_EQ(queue.dropped(), 0u);
}

TEST(ViewerQueue, UnderAWindowAWaitingFrameIsReplacedByItsWorldsNewest) {
  ViewerQueue queue(8);
  queue.SetWindow(1);
  ASSERT_TRUE(queue.Push(FrameOf(1, "1a")));
  EXPECT_EQ(*queue.Pop()->bytes, "1a");
  EXPECT_FALSE(queue.Pop().has_value());
  for (const char* name : {"1b", "1c", "1d"}) queue.Push(FrameOf(1, name));
  queue.Push(FrameOf(2, "2a"));
  EXPECT_EQ(queue.dropped(), 2u) << "1b and 1c were replaced, each counted";
  ASSERT_TRUE(*queue.Ack(1));
  EXPECT_EQ(*queue.Pop()->bytes, "1d");
  EXPECT_FALSE(queue.Pop().has_value());
  ASSERT_TRUE(*queue.Ack(1));
  EXPECT_EQ(*queue.Pop()->bytes, "2a");
}

TEST(ViewerQueue, RefusesAnAckOfMoreFramesThanAreInFlight) {
  ViewerQueue queue(8);
  ASSERT_TRUE(queue.Push(FrameOf(1, "a")));
  queue.Pop();
  EXPECT_TRUE(queue.Ack(0).ok());
  auto ack = queue.Ack(2);
  ASSERT_FALSE(ack.ok());
  EXPECT_NE(ack.status().message().find("an ack of 2 frames, but 1 were sent"), std::string::npos)
      << ack.status().message();
  EXPECT_TRUE(queue.Ack(1).ok());
  EXPECT_FALSE(queue.Ack(1).ok()) << "a frame is acknowledged once";
}

TEST(ViewerQueue, WithoutAWindowFramesOfOneWorldAreNotReplaced) {
  ViewerQueue queue(8);
  ASSERT_TRUE(queue.Push(FrameOf(1, "a")));
  queue.Push(FrameOf(1, "b"));
  EXPECT_EQ(*queue.Pop()->bytes, "a");
  EXPECT_EQ(*queue.Pop()->bytes, "b");
  EXPECT_EQ(queue.dropped(), 0u);
}

TEST(ViewerCommand, ParsesWatchAndUnwatchWithSixtyFourBitIds) {
  auto watch =
      ParseViewerCommand(R"({"cmd": "watch", "world": "18345102200158624616", "source": 1})", 2);
  ASSERT_TRUE(watch.ok()) << watch.status().message();
  EXPECT_EQ(watch->kind, ViewerCommand::Kind::kWatch);
  EXPECT_EQ(watch->world.world_id, 18345102200158624616u);
  EXPECT_EQ(watch->world.source, 1);
  auto ack = ParseViewerCommand(R"({"cmd": "ack", "frames": 3})", 1);
  ASSERT_TRUE(ack.ok()) << ack.status().message();
  EXPECT_EQ(ack->kind, ViewerCommand::Kind::kAck);
  EXPECT_EQ(ack->frames, 3u);
  auto unwatch = ParseViewerCommand(R"({"cmd": "unwatch", "world": 7})", 1);
  ASSERT_TRUE(unwatch.ok()) << unwatch.status().message();
  EXPECT_EQ(unwatch->kind, ViewerCommand::Kind::kUnwatch);
  EXPECT_EQ(unwatch->world.source, 0);
}

TEST(ViewerCommand, RefusesBadInputNamingTheFault) {
  const std::pair<std::string, std::string> cases[] = {
      {"", "not JSON"},
      {"\xff\xfe", "not JSON"},
      {"42", "not a JSON object"},
      {R"({"world": "1"})", "no \"cmd\""},
      {R"({"cmd": "shutdown", "world": "1"})", "unknown command \"shutdown\""},
      {R"({"cmd": "watch"})", "no \"world\""},
      {R"({"cmd": "watch", "world": "-1"})", "decimal world id"},
      {R"({"cmd": "watch", "world": "99999999999999999999"})", "decimal world id"},
      {R"({"cmd": "watch", "world": "0"})", "world id 0"},
      {R"({"cmd": "watch", "world": 1.5})", "string of digits"},
      {R"({"cmd": "watch", "world": "1", "source": 1})", "[0, 1)"},
      {R"({"cmd": "watch", "world": "1", "source": "0"})", "[0, 1)"},
      {std::string(kMaxCommandBytes + 1, ' '), "more than the 4096"},
      {R"({"cmd": "ack"})", "\"frames\" of an ack must be an integer >= 0"},
      {R"({"cmd": "ack", "frames": -1})", "\"frames\" of an ack must be"},
      {R"({"cmd": "ack", "frames": 1.5})", "\"frames\" of an ack must be"},
      {R"({"cmd": "ack", "frames": "3"})", "\"frames\" of an ack must be"},
  };
  for (const auto& [text, fault] : cases) {
    auto parsed = ParseViewerCommand(text, 1);
    ASSERT_FALSE(parsed.ok()) << text;
    EXPECT_NE(parsed.status().message().find(fault), std::string::npos)
        << parsed.status().message();
    EXPECT_NE(parsed.status().message().find("send {\"cmd\": \"watch\""), std::string::npos)
        << "every refusal says what to send instead";
  }
}

TEST(ViewerCommand, ParsesTheControlCommandsAndTheirRefusals) {
  auto create = ParseViewerCommand(R"({"cmd": "create", "source": 1, "tick_rate_hz": 30})", 2);
  ASSERT_TRUE(create.ok()) << create.status().message();
  EXPECT_EQ(create->kind, ViewerCommand::Kind::kCreate);
  EXPECT_TRUE(create->controls());
  EXPECT_EQ(create->world.source, 1);
  EXPECT_EQ(create->tick_rate_hz, 30);
  EXPECT_EQ(ParseViewerCommand(R"({"cmd": "create"})", 1)->tick_rate_hz, kDefaultPlayTickRateHz);
  auto act = ParseViewerCommand(R"({"cmd": "act", "world": "7", "action": "down"})", 1);
  ASSERT_TRUE(act.ok()) << act.status().message();
  EXPECT_EQ(act->action, p2p::Action::kDown);
  EXPECT_EQ(act->world.world_id, 7u);
  EXPECT_FALSE(ParseViewerCommand(R"({"cmd": "watch", "world": "7"})", 1)->controls());
  for (const auto& [text, fault] : std::vector<std::pair<std::string, std::string>>{
           {R"({"cmd": "create", "tick_rate_hz": 0})", "\"tick_rate_hz\" must be"},
           {R"({"cmd": "create", "tick_rate_hz": 1000})", "\"tick_rate_hz\" must be"},
           {R"({"cmd": "act", "world": "7"})", "no \"action\""},
           {R"({"cmd": "act", "world": "7", "action": "fire"})", "unknown action \"fire\""},
           {R"({"cmd": "act", "action": "up"})", "no \"world\""}}) {
    auto command = ParseViewerCommand(text, 1);
    ASSERT_FALSE(command.ok()) << text;
    EXPECT_NE(command.status().message().find(fault), std::string::npos)
        << command.status().message();
  }
}

TEST(ListenAddress, TellsLoopbackFromOtherAddresses) {
  for (const char* text : {"127.0.0.1:8080", "localhost:0", "[::1]:80", "127.1.2.3:9"}) {
    auto address = ParseListenAddress(text);
    ASSERT_TRUE(address.ok()) << address.status().message();
    EXPECT_TRUE(address->loopback) << text;
  }
  for (const char* text : {"0.0.0.0:8080", "[::]:8080", "192.168.1.5:80"}) {
    auto address = ParseListenAddress(text);
    ASSERT_TRUE(address.ok()) << address.status().message();
    EXPECT_FALSE(address->loopback) << text;
  }
  EXPECT_EQ(ParseListenAddress("[::1]:80")->host, "::1");
  for (const char* text : {"127.0.0.1", "127.0.0.1:70000", "127.0.0.1:x", "example.org:80"}) {
    auto address = ParseListenAddress(text);
    ASSERT_FALSE(address.ok()) << text;
    EXPECT_NE(address.status().message().find("HOST:PORT"), std::string::npos);
  }
}

TEST(FrameMessage, HeaderThenTheWireDataAsTheServerSentIt) {
  pong::v1::StreamFrame frame;
  frame.set_action(pong::v1::ACTION_DOWN);
  auto& obs = *frame.mutable_observation();
  obs.set_world_id(0x0102030405060708u);
  obs.set_episode(3);
  obs.set_step(41);
  obs.set_reward(1.0);
  obs.set_truncated(true);
  auto& wire = *obs.mutable_frame();
  wire.set_width(10);
  wire.set_height(3);
  wire.set_encoding(pong::v1::FRAME_ENCODING_ROW_RUNS);
  wire.set_data(std::string("\x02\x01\x02\x03\x01\x00\x01\x00\x0a", 9));

  const std::string message = EncodeFrameMessage(2, frame, 1234.5);
  ASSERT_EQ(message.size(), kFrameHeaderBytes + 9);
  const auto at = [&](size_t offset, auto value) {
    std::memcpy(&value, message.data() + offset, sizeof(value));
    return value;
  };
  EXPECT_EQ(at(0, uint8_t{}), kFrameMessageKind);
  EXPECT_EQ(at(1, uint8_t{}), pong::v1::FRAME_ENCODING_ROW_RUNS);
  EXPECT_EQ(at(2, uint8_t{}), pong::v1::ACTION_DOWN);
  EXPECT_EQ(at(3, uint8_t{}), 2) << "bit 1: truncated";
  EXPECT_EQ(at(4, uint16_t{}), 2);
  EXPECT_EQ(at(6, uint16_t{}), 10);
  EXPECT_EQ(at(8, uint16_t{}), 3);
  EXPECT_EQ(at(12, uint32_t{}), 3u);
  EXPECT_EQ(at(16, uint32_t{}), 41u);
  EXPECT_EQ(at(24, uint64_t{}), 0x0102030405060708u);
  EXPECT_EQ(at(32, double{}), 1.0);
  EXPECT_EQ(at(40, double{}), 1234.5);
  EXPECT_EQ(message.substr(kFrameHeaderBytes), wire.data());
}

void WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

constexpr char kHeader[] =
    "agent,trial,episode,hits,steps,return,reached_cap,variables,world_seed,agent_seed\n";

std::string Row(const std::string& agent, int trial, int episode, int hits) {
  return "\"" + agent + "\"," + std::to_string(trial) + "," + std::to_string(episode) + "," +
         std::to_string(hits) + ",100,0,0,\"\",1,2\n";
}

TEST(ExperimentWatcher, FollowsTheDirectoryAsUnitsAppearWithTheIntervalsOfSummaryJson) {
  const auto dir = pong::testing::UniqueTempPath("watched-experiment");
  std::filesystem::remove_all(dir);
  ExperimentWatcher watcher(dir);
  watcher.Refresh();
  EXPECT_FALSE(watcher.has_manifest()) << "a directory not there yet is waited for";
  EXPECT_EQ(watcher.error(), "");

  WriteFile(dir / "experiment.json",
            R"({"agents": [{"name": "random"}, {"name": "full"}], "episodes": 2, )"
            R"("trials": 5, "shard": "1/2", "experiment": "fig5"})");
  for (int trial : {1, 3}) {
    WriteFile(dir / "units" / fmt::format("trial-{:06d}-agent-01.csv", trial),
              kHeader + Row("full", trial, 1, trial - 1) + Row("full", trial, 2, 4));
  }
  WriteFile(dir / "units" / "trial-000001-agent-00.csv.tmp", "half written");
  watcher.Refresh();
  ASSERT_TRUE(watcher.has_manifest());
  EXPECT_EQ(watcher.trials_planned(), 2) << "trials 1 and 3 of 5 are shard 1/2's";
  EXPECT_EQ(watcher.units_total(), 4);
  EXPECT_EQ(watcher.units_done(), 2);
  EXPECT_EQ(watcher.trials_done(), 0) << "no trial has both arms done";
  const auto curve = watcher.Curve(1);
  ASSERT_EQ(curve.size(), 2u);
  EXPECT_EQ(curve[0].trials, 2);
  EXPECT_DOUBLE_EQ(curve[0].mean_hits, 1.0);
  // Hits 0 and 2: s = sqrt(2), t(0.975, 1) = 12.7062047361747.
  EXPECT_NEAR(curve[0].ci95_high - 1.0, 12.7062047361747, 1e-9);
  EXPECT_DOUBLE_EQ(curve[1].ci95_low, 4.0) << "no variance, no width";
  EXPECT_TRUE(watcher.Curve(0).empty());

  WriteFile(dir / "units" / "trial-000001-agent-00.csv", kHeader + Row("random", 1, 1, 3));
  watcher.Refresh();
  EXPECT_EQ(watcher.trials_done(), 1);
  EXPECT_EQ(watcher.RowsCsv(), kHeader + Row("random", 1, 1, 3) + Row("full", 1, 1, 0) +
                                   Row("full", 1, 2, 4) + Row("full", 3, 1, 2) +
                                   Row("full", 3, 2, 4))
      << "by trial, then arm, as trials.csv";

  WriteFile(dir / "units" / "trial-000003-agent-00.csv", kHeader + Row("full", 3, 1, 3));
  watcher.Refresh();
  EXPECT_NE(watcher.error().find("trial-000003-agent-00.csv is not a unit of agent 'random'"),
            std::string::npos)
      << watcher.error();
  EXPECT_EQ(watcher.units_done(), 3) << "the bad unit is not read";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pong::web
