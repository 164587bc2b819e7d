#include "pong/client/server_error.h"

#include <fmt/format.h>

#include "pong/v1/error_codes.h"

namespace pong::client {

p2p::Status StatusFromError(const pong::v1::Error& error) {
  const std::string& name = pong::v1::ErrorCode_Name(error.code());
  return {pong::v1::StatusCodeFromErrorCode(error.code()),
          fmt::format("server error {}: {}",
                      name.empty() ? std::to_string(static_cast<int>(error.code())) : name,
                      error.message())};
}

}  // namespace pong::client
