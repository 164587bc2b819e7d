#include "bench/bench_keys.h"

#include <fmt/format.h>
#include <stdlib.h>

#include <filesystem>

#include "pong/keys/curve_key.h"

namespace pong::bench {

p2p::Result<std::unique_ptr<BenchKeys>> BenchKeys::Create() {
  std::string pattern =
      (std::filesystem::temp_directory_path() / "pong-bench-keys-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    return p2p::Unavailable(
        fmt::format("cannot make a directory for the CURVE keys ({})", pattern));
  }
  std::unique_ptr<BenchKeys> keys(new BenchKeys);
  keys->directory_ = pattern;
  auto server = keys::GenerateKeyPair();
  if (!server.ok()) return server.status();
  auto client = keys::GenerateKeyPair();
  if (!client.ok()) return client.status();
  for (const auto& [name, pair] : {std::pair{"server", &*server}, std::pair{"client", &*client}}) {
    if (auto s = keys::WriteKeyPair(keys->directory_ + "/" + name, *pair); !s.ok()) return s;
  }
  keys->server_public_key_ = server->public_key;
  keys->client_secret_key_ = client->secret_key;
  return keys;
}

BenchKeys::~BenchKeys() {
  std::error_code ignored;
  std::filesystem::remove_all(directory_, ignored);
}

std::vector<std::string> BenchKeys::ServerArgs() const {
  return {"--curve-secret-key", directory_ + "/server.key", "--authorized-keys",
          directory_ + "/client.pub"};
}

}  // namespace pong::bench
