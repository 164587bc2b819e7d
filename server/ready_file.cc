#include "server/ready_file.h"

#include <filesystem>
#include <fstream>
#include <system_error>

namespace pong::server {

bool WriteReadyFile(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) return false;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  return !ec;
}

}  // namespace pong::server
