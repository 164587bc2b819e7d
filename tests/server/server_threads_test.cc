// pong-server --threads N over the real binary: the same request sequence gets the same
// replies byte for byte whatever N (world ids aside, which are random), with pipelined
// requests answered in order, batches spanning shards answered whole, a client's worlds
// spread over the threads, requests on no world seeing the effects of the requests before
// them (ListWorlds, quotas), and the conformance suite passing.

#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "pong/v1/pong.pb.h"
#include "tests/support/server_process.h"
#include "tests/support/test_client.h"
#include "tests/support/tool_run.h"
#include "tests/support/wire_peer.h"

namespace {

using pong::testing::ServerProcess;
using pong::testing::StartServer;
using pong::testing::WirePeer;

constexpr int kWorlds = 8;

// A raw DEALER that pipelines: sends requests without waiting (each with the connection's
// next request id, from 1), then reads replies in order.
void Send(WirePeer& pipe, pong::v1::Request request) { pipe.Send(request); }
// The next reply; an empty Response when none comes within the peer's timeout.
pong::v1::Response Receive(WirePeer& pipe) { return pipe.Receive().value_or(pong::v1::Response{}); }
pong::v1::Response Ask(WirePeer& pipe, pong::v1::Request request) {
  Send(pipe, std::move(request));
  return Receive(pipe);
}

pong::v1::Request Create(uint64_t seed) {
  pong::v1::Request r;
  r.mutable_create_world()->set_seed(seed);
  return r;
}

pong::v1::Request Step(uint64_t id, int t) {
  pong::v1::Request r;
  r.mutable_step()->set_world_id(id);
  r.mutable_step()->set_action(static_cast<pong::v1::Action>(1 + t % 3));
  return r;
}

// Replaces world ids (random per server) by their creation index, and clears what depends on
// time, so that two servers' replies compare byte for byte.
class Normalizer {
 public:
  void Learn(uint64_t id) { index_.emplace(id, index_.size() + 1); }
  std::string operator()(pong::v1::Response response) const {
    const auto fix = [this](uint64_t id) {
      const auto it = index_.find(id);
      return it == index_.end() ? id : it->second;
    };
    const auto fix_message = [this](pong::v1::Error& error) {
      std::string message = error.message();
      for (const auto& [id, index] : index_) {
        const std::string text = std::to_string(id);
        std::string out;
        size_t from = 0;
        for (size_t at = message.find(text); at != std::string::npos;
             at = message.find(text, from)) {
          out.append(message, from, at - from).push_back('#');
          out.append(std::to_string(index));
          from = at + text.size();
        }
        message = out.append(message, from);
      }
      error.set_message(message);
    };
    if (response.has_error()) fix_message(*response.mutable_error());
    if (response.has_observation()) {
      response.mutable_observation()->set_world_id(fix(response.observation().world_id()));
    }
    if (response.has_batch()) {
      for (auto& result : *response.mutable_batch()->mutable_results()) {
        if (result.has_observation()) {
          result.mutable_observation()->set_world_id(fix(result.observation().world_id()));
        }
        if (result.has_error()) fix_message(*result.mutable_error());
      }
    }
    if (response.has_create_world()) {
      auto* spec = response.mutable_create_world()->mutable_spec();
      spec->set_world_id(fix(spec->world_id()));
      spec->clear_stream_topic();
    }
    if (response.has_close_world()) {
      response.mutable_close_world()->set_world_id(fix(response.close_world().world_id()));
    }
    if (response.has_list_worlds()) {
      auto* list = response.mutable_list_worlds();
      list->clear_uptime_seconds();
      for (auto& w : *list->mutable_worlds()) {
        w.set_world_id(fix(w.world_id()));
        w.clear_idle_seconds();
      }
      std::sort(list->mutable_worlds()->begin(), list->mutable_worlds()->end(),
                [](const auto& a, const auto& b) { return a.world_id() < b.world_id(); });
    }
    return response.SerializeAsString();
  }

 private:
  std::map<uint64_t, uint64_t> index_;
};

struct Session {
  std::vector<uint64_t> worlds;      // as created, on this server
  std::vector<std::string> replies;  // normalized, in order
  uint32_t threads = 0;
};

// Creates kWorlds worlds, then pipelines resets, batches over every world, single steps,
// listings, a close followed by a create at the client's world quota, and a batch naming the
// closed world, and reads every reply.
Session Play(const ServerProcess& server) {
  WirePeer pipe(server.endpoint(), 10000);
  Session session;
  Normalizer normalize;
  pong::v1::Request handshake;
  handshake.mutable_handshake()->set_protocol_version(pong::v1::PROTOCOL_VERSION_1);
  session.threads = Ask(pipe, handshake).handshake().threads();
  for (int i = 0; i < kWorlds; ++i) {
    const auto reply = Ask(pipe, Create(100 + i));
    session.worlds.push_back(reply.create_world().spec().world_id());
    normalize.Learn(session.worlds.back());
    session.replies.push_back(normalize(reply));
  }
  int sent = 0;
  pong::v1::Request resets;
  for (uint64_t id : session.worlds)
    resets.mutable_batch()->add_items()->mutable_reset()->set_world_id(id);
  Send(pipe, resets);
  ++sent;
  for (int t = 0; t < 80; ++t) {
    if (t % 2 == 0) {
      pong::v1::Request batch;
      for (int i = 0; i < kWorlds; ++i) {
        auto* step = batch.mutable_batch()->add_items()->mutable_step();
        step->set_world_id(session.worlds[i]);
        step->set_action(static_cast<pong::v1::Action>(1 + (t + i) % 3));
      }
      Send(pipe, batch);
      ++sent;
    } else {
      for (int i = 0; i < kWorlds; ++i, ++sent) Send(pipe, Step(session.worlds[i], t + i));
    }
    if (t % 10 == 9) {
      pong::v1::Request list;
      list.mutable_list_worlds();
      Send(pipe, list);
      ++sent;
    }
  }
  pong::v1::Request close;
  close.mutable_close_world()->set_world_id(session.worlds[1]);
  Send(pipe, close);
  Send(pipe, Create(999));  // at the quota of kWorlds: only once the close is done
  pong::v1::Request mixed;
  for (int i = 0; i < 3; ++i) {
    auto* step = mixed.mutable_batch()->add_items()->mutable_step();
    step->set_world_id(session.worlds[i]);
    step->set_action(pong::v1::ACTION_DOWN);
  }
  Send(pipe, mixed);
  sent += 3;
  for (int i = 0; i < sent; ++i) {
    const pong::v1::Response reply = Receive(pipe);
    EXPECT_EQ(reply.request_id(), static_cast<uint64_t>(kWorlds + 2 + i)) << "in order";
    if (reply.has_create_world()) normalize.Learn(reply.create_world().spec().world_id());
    session.replies.push_back(normalize(reply));
  }
  return session;
}

std::vector<std::string> ServerArgs(int threads) {
  return {"--threads", std::to_string(threads), "--max-client-worlds", std::to_string(kWorlds)};
}

TEST(Threads, RepliesAreTheSameByteForByteWhateverTheThreadCount) {
  const Session one = Play(StartServer(ServerArgs(1)));
  ASSERT_EQ(one.threads, 1u);
  for (int threads : {2, 3}) {
    const Session many = Play(StartServer(ServerArgs(threads)));
    ASSERT_EQ(many.threads, static_cast<uint32_t>(threads));
    ASSERT_EQ(many.replies.size(), one.replies.size());
    for (size_t i = 0; i < one.replies.size(); ++i) {
      EXPECT_TRUE(many.replies[i] == one.replies[i])
          << "reply " << i << " at " << threads << " threads";
    }
  }
}

TEST(Threads, RequestsOnNoWorldSeeTheEffectsOfThePipelinedRequestsBeforeThem) {
  const Session session = Play(StartServer(ServerArgs(2)));
  const size_t n = session.replies.size();
  pong::v1::Response create, batch;
  ASSERT_TRUE(create.ParseFromString(session.replies[n - 2]));
  ASSERT_TRUE(batch.ParseFromString(session.replies[n - 1]));
  EXPECT_TRUE(create.has_create_world()) << "the close ran first: " << create.DebugString();
  ASSERT_EQ(batch.batch().results_size(), 3);
  // Worlds 0 and 2 are open (their episodes may be over); world 1 was closed before.
  EXPECT_NE(batch.batch().results(0).error().code(), pong::v1::ERROR_CODE_NOT_FOUND);
  EXPECT_EQ(batch.batch().results(1).error().code(), pong::v1::ERROR_CODE_NOT_FOUND);
  EXPECT_NE(batch.batch().results(2).error().code(), pong::v1::ERROR_CODE_NOT_FOUND);
  // The listing after the first ten steps of each world shows them.
  pong::v1::Response list;
  for (const auto& bytes : session.replies) {
    pong::v1::Response r;
    r.ParseFromString(bytes);
    if (r.has_list_worlds()) {
      list = r;
      break;
    }
  }
  ASSERT_EQ(list.list_worlds().worlds_size(), kWorlds);
  for (const auto& w : list.list_worlds().worlds()) EXPECT_EQ(w.step(), 10u);
}

TEST(Threads, AClientsWorldsSpreadEvenlyOverTheThreads) {
  for (int threads : {2, 3}) {
    const Session session = Play(StartServer(ServerArgs(threads)));
    std::vector<int> per_thread(static_cast<size_t>(threads));
    for (uint64_t id : session.worlds) ++per_thread[id % static_cast<uint64_t>(threads)];
    for (int count : per_thread) {
      EXPECT_GE(count, kWorlds / threads);
      EXPECT_LE(count, kWorlds / threads + 1);
    }
  }
}

// Runs pong-conformance against a server at `threads` threads; its summary line.
std::string Conformance(int threads, int& exit_code) {
  auto server =
      StartServer({"--threads", std::to_string(threads), "--max-worlds", "16", "--ground-truth"});
  const std::string command = std::string(PONG_CONFORMANCE_BINARY) + " --server " +
                              server.endpoint() + " --stream " + server.stream_endpoint() +
                              " --max-worlds 16";
  const pong::testing::ToolRun run = pong::testing::RunTool(command);
  exit_code = run.exit_status;
  std::istringstream lines(run.output);
  std::string last;
  for (std::string line; std::getline(lines, line);) last = line;
  return last;
}

TEST(Threads, TheConformanceSuitePassesAtOneAndTwoThreads) {
  for (int threads : {1, 2}) {
    int exit_code = -1;
    const std::string summary = Conformance(threads, exit_code);
    std::smatch match;
    ASSERT_TRUE(std::regex_match(summary, match, std::regex(R"((\d+) passed, 0 failed)")))
        << threads << " threads: " << summary;
    EXPECT_GE(std::stoi(match[1]), 38);
    EXPECT_EQ(exit_code, 0);
  }
}

}  // namespace
