#include "agent/cli/server_pool.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <map>
#include <optional>

namespace bootstrap::cli {

struct ServerPool::Impl {
  std::vector<std::string> endpoints;
  pong::client::ClientOptions options;  // timeout and CURVE keys of every client
  // The embedded server, when no endpoint was given; its clients connect in its context.
  std::optional<pong::server::EmbeddedServer> embedded;
};

ServerPool::ServerPool(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ServerPool::ServerPool(ServerPool&&) noexcept = default;
ServerPool& ServerPool::operator=(ServerPool&&) noexcept = default;
ServerPool::~ServerPool() = default;

void AddEmbeddedTransportFlag(CLI::App& command, pong::server::EmbeddedTransport& transport) {
  const std::map<std::string, pong::server::EmbeddedTransport> names = {
      {"in-process", pong::server::EmbeddedTransport::kInProcess},
      {"socket", pong::server::EmbeddedTransport::kSocket}};
  command
      .add_option("--embedded-transport", transport,
                  "Without --server: how the clients reach the embedded server, by direct calls "
                  "(in-process, the default) or over an inproc:// ZeroMQ socket to a server "
                  "thread (socket); results do not depend on it")
      ->transform(CLI::CheckedTransformer(names))
      ->option_text("in-process|socket")
      ->default_str("in-process");
}

void AddFramesFlag(CLI::App& command, FramesChoice& frames) {
  const std::map<std::string, FramesChoice> names = {{"auto", FramesChoice::kAuto},
                                                     {"packed", FramesChoice::kPacked},
                                                     {"row-runs", FramesChoice::kRowRuns},
                                                     {"row-delta", FramesChoice::kRowDelta}};
  command
      .add_option("--frames", frames,
                  "How the worlds send their frames: bit-packed, 7,500 B a frame (packed), as "
                  "the runs of each row's lit pixels, about 400 B (row-runs), as the runs of the "
                  "rows that changed since the world's previous frame (row-delta), or packed for "
                  "the embedded server and over a socket row-delta where the server offers it, "
                  "else row-runs (auto, the default); results do not depend on it")
      ->transform(CLI::CheckedTransformer(names))
      ->option_text("auto|packed|row-runs|row-delta")
      ->default_str("auto");
}

p2p::Result<ServerPool> ServerPool::Open(const std::vector<std::string>& servers,
                                         const CurveKeyFiles& key_files, int timeout_ms,
                                         pong::server::EmbeddedTransport embedded,
                                         bool truth_served) {
  auto impl = std::make_unique<Impl>();
  impl->options.timeout_ms = timeout_ms;
  if (auto s = pong::client::LoadCurveKeys(key_files, impl->options); !s.ok()) {
    return s;
  }
  if (!servers.empty()) {
    impl->endpoints = servers;
    return ServerPool(std::move(impl));
  }
  auto server = pong::server::EmbeddedServer::Start(
      pong::client::Context(), {.transport = embedded, .ground_truth = truth_served});
  if (!server.ok()) return server.status();
  impl->embedded.emplace(std::move(server).value());
  impl->endpoints = {impl->embedded->endpoint()};
  return ServerPool(std::move(impl));
}

pong::v1::FrameEncoding ServerPool::Encoding(FramesChoice frames,
                                             const pong::v1::HandshakeReply* server) const {
  switch (frames) {
    case FramesChoice::kPacked:
      return pong::v1::FRAME_ENCODING_PACKED_BITS;
    case FramesChoice::kRowRuns:
      return pong::v1::FRAME_ENCODING_ROW_RUNS;
    case FramesChoice::kRowDelta:
      return pong::v1::FRAME_ENCODING_ROW_DELTA;
    case FramesChoice::kAuto:
      break;
  }
  if (impl_->embedded) return pong::v1::FRAME_ENCODING_PACKED_BITS;
  const bool offers_delta =
      server != nullptr &&
      std::find(server->encodings().begin(), server->encodings().end(),
                pong::v1::FRAME_ENCODING_ROW_DELTA) != server->encodings().end();
  return offers_delta ? pong::v1::FRAME_ENCODING_ROW_DELTA : pong::v1::FRAME_ENCODING_ROW_RUNS;
}

size_t ServerPool::size() const { return impl_->endpoints.size(); }

const std::string& ServerPool::endpoint(size_t i) const { return impl_->endpoints.at(i); }

p2p::Result<pong::client::Client> ServerPool::Connect(size_t i, const std::string& client_name,
                                                      std::optional<int> timeout_ms) const {
  pong::client::ClientOptions options = impl_->options;
  if (timeout_ms) options.timeout_ms = *timeout_ms;
  if (impl_->embedded) options.context = impl_->embedded->context();
  options.client_name = client_name;
  return pong::client::Client::Connect(impl_->endpoints.at(i), options);
}

}  // namespace bootstrap::cli
