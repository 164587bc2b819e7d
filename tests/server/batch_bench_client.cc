// batch_bench_client: drives a pong-server for a measurement of the server alone (e.g. under
// callgrind): creates --worlds lock-step worlds in --encoding, resets them in one Batch, then
// sends --batches Batches of one Step item per world (a world whose episode ended gets a Reset
// item instead), reading each reply on the raw wire without decoding its frames, so that the
// client costs the server nothing it would not cost with any client. Prints the world steps and
// the reply bytes. Exits 1 on an error reply or a missing one.

#include <CLI/CLI.hpp>

#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <zmq.hpp>

#include "client/conformance/wire_connection.h"
#include "pong/v1/pong.pb.h"

namespace {

// Sends `request` and returns its reply; exits on an error or no reply.
pong::v1::Response Call(pong::conformance::WireConnection& connection, pong::v1::Request& request) {
  auto reply = connection.Call(request);
  if (!reply || reply->has_error()) {
    std::fprintf(stderr, "batch_bench_client: %s\n",
                 reply ? reply->error().message().c_str() : "no reply");
    std::exit(1);
  }
  return *std::move(reply);
}

}  // namespace

int main(int argc, char** argv) try {
  CLI::App app{"batch_bench_client: steps worlds of a pong-server in batches, frames unread"};
  std::string endpoint = "tcp://127.0.0.1:5555";
  int encoding = pong::v1::FRAME_ENCODING_ROW_RUNS;
  int worlds = 64;
  int batches = 1000;
  app.add_option("--server", endpoint, "The server's request endpoint");
  app.add_option("--encoding", encoding, "The worlds' FrameEncoding number (3: ROW_RUNS)")
      ->check(CLI::Range(1, 4));
  app.add_option("--worlds", worlds, "Worlds, one item each per batch")->check(CLI::Range(1, 1024));
  app.add_option("--batches", batches, "Batches of steps")->check(CLI::Range(0, 10000000));
  CLI11_PARSE(app, argc, argv);

  zmq::context_t context(1);
  pong::conformance::WireConnection connection(context, endpoint, zmq::socket_type::dealer, 30000);
  pong::v1::Request request;
  std::vector<uint64_t> ids;
  for (int i = 0; i < worlds; ++i) {
    request.Clear();
    request.mutable_create_world()->set_seed(1 + static_cast<uint64_t>(i));
    request.mutable_create_world()->set_encoding(static_cast<pong::v1::FrameEncoding>(encoding));
    ids.push_back(Call(connection, request).create_world().spec().world_id());
  }
  pong::v1::Request batch;
  for (const uint64_t id : ids)
    batch.mutable_batch()->add_items()->mutable_reset()->set_world_id(id);
  pong::v1::Response reply = Call(connection, batch);
  uint64_t steps = 0;
  uint64_t reply_bytes = 0;
  for (int t = 0; t < batches; ++t) {
    for (int i = 0; i < worlds; ++i) {
      const auto& obs = reply.batch().results(i).observation();
      auto* item = batch.mutable_batch()->mutable_items(i);
      if (obs.terminated() || obs.truncated()) {
        item->mutable_reset()->set_world_id(ids[static_cast<size_t>(i)]);
      } else {
        item->mutable_step()->set_world_id(ids[static_cast<size_t>(i)]);
        item->mutable_step()->set_action(static_cast<pong::v1::Action>(1 + (t + i) % 3));
        ++steps;
      }
    }
    reply = Call(connection, batch);
    reply_bytes += reply.ByteSizeLong();
  }
  std::printf("world_steps=%llu reply_bytes_per_batch=%.0f\n",
              static_cast<unsigned long long>(steps),
              batches > 0 ? static_cast<double>(reply_bytes) / batches : 0.0);
  return 0;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11), not ours
  std::fprintf(stderr, "batch_bench_client: %s\n", e.what());
  return 1;
}
