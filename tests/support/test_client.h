#pragma once

// Networked-test helpers over the real server: start a pong-server (tests/support/
// server_process.h) and connect a client to it, recording a GoogleTest failure when either
// does not work.

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "pong/client/client.h"
#include "tests/support/server_process.h"

namespace pong::testing {

inline ServerProcess StartServer(const std::vector<std::string>& args = {},
                                 const std::string& stderr_path = "",
                                 const std::string& stdout_path = "") {
  auto server = ServerProcess::Start(args, stderr_path, stdout_path);
  EXPECT_TRUE(server.ok()) << server.status().message();
  return std::move(server).value();
}

inline client::Client Connect(const std::string& endpoint, int timeout_ms = 5000) {
  client::ClientOptions options;
  options.timeout_ms = timeout_ms;
  auto client = client::Client::Connect(endpoint, options);
  EXPECT_TRUE(client.ok()) << client.status().message();
  return std::move(client).value();
}

inline client::Client Connect(const ServerProcess& server, int timeout_ms = 5000) {
  return Connect(server.endpoint(), timeout_ms);
}

// Connects with `options` (e.g. CURVE keys).
inline client::Client Connect(const ServerProcess& server, const client::ClientOptions& options) {
  auto client = client::Client::Connect(server.endpoint(), options);
  EXPECT_TRUE(client.ok()) << client.status().message();
  return std::move(client).value();
}

// A fixture whose tests share one pong-server: started before the suite's first test, stopped
// after its last.
class SharedServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto server = ServerProcess::Start();
    ASSERT_TRUE(server.ok()) << server.status().message();
    server_ = new ServerProcess(std::move(server).value());
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  static client::Client Connect() { return testing::Connect(*server_); }

  static inline ServerProcess* server_ = nullptr;
};

}  // namespace pong::testing
