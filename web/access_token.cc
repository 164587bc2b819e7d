#include "web/access_token.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace pong::web {

p2p::Result<std::string> ReadAccessToken(const std::string& path) {
  std::ifstream in(path);
  if (!in) return p2p::InvalidArgument(fmt::format("--token-file {}: cannot read it", path));
  std::ostringstream text;
  text << in.rdbuf();
  std::string token = text.str();
  const auto space = [](char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; };
  while (!token.empty() && space(token.back())) token.pop_back();
  token.erase(token.begin(), std::find_if_not(token.begin(), token.end(), space));
  const auto allowed = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '~' || c == '-';
  };
  if (token.size() < kMinTokenChars || !std::all_of(token.begin(), token.end(), allowed)) {
    return p2p::InvalidArgument(fmt::format(
        "--token-file {}: the token must be {} or more of A-Z a-z 0-9 . _ ~ - (e.g. `openssl "
        "rand -hex 32 > {}`)",
        path, kMinTokenChars, path));
  }
  return token;
}

}  // namespace pong::web
