#pragma once

// BenchKeys: the CURVE keys of pong-bench's CURVE rows, made for one run with the keygen's own
// code (pong/keys/curve_key.h, what pong-keygen runs): a server key pair and a client key pair,
// written as pong-keygen writes them into a fresh temporary directory that is removed with the
// object. The pong-server children read the server's secret key and the client's public key
// (as its only authorized key) from there; the client rows get the two keys as text.

#include <memory>
#include <string>
#include <vector>

#include "pong/common/status.h"

namespace pong::bench {

class BenchKeys {
 public:
  // kUnavailable when the directory or the keys cannot be made.
  static p2p::Result<std::unique_ptr<BenchKeys>> Create();
  ~BenchKeys();
  BenchKeys(const BenchKeys&) = delete;
  BenchKeys& operator=(const BenchKeys&) = delete;

  // pong-server's flags for them: --curve-secret-key DIR/server.key --authorized-keys
  // DIR/client.pub.
  std::vector<std::string> ServerArgs() const;
  // What the client rows connect with (ClientOptions::server_public_key, client_secret_key).
  const std::string& server_public_key() const { return server_public_key_; }
  const std::string& client_secret_key() const { return client_secret_key_; }

 private:
  BenchKeys() = default;

  std::string directory_;
  std::string server_public_key_;
  std::string client_secret_key_;
};

}  // namespace pong::bench
