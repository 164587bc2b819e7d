#include "agent/analysis/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

namespace bootstrap::analysis {
namespace {

p2p::Status OsError(const std::string& what, const std::filesystem::path& path) {
  return p2p::Unavailable(fmt::format("{} {}: {}", what, path.string(), std::strerror(errno)));
}

}  // namespace

p2p::Status WriteFileAtomically(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return OsError("cannot create", tmp);
  size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      auto status = OsError("cannot write", tmp);
      ::close(fd);
      return status;
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) {
    auto status = OsError("cannot fsync", tmp);
    ::close(fd);
    return status;
  }
  if (::close(fd) != 0) return OsError("cannot close", tmp);
  if (::rename(tmp.c_str(), path.c_str()) != 0) return OsError("cannot rename to", path);
  // The rename is durable only once the directory entry is on disk.
  const auto dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0) return OsError("cannot open directory", dir);
  const int rc = ::fsync(dir_fd);
  ::close(dir_fd);
  if (rc != 0) return OsError("cannot fsync directory", dir);
  return p2p::Status::Ok();
}

p2p::Result<std::string> ReadFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return p2p::NotFound(fmt::format("no file {}", path.string()));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return OsError("cannot open", path);
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) return OsError("cannot read", path);
  return content.str();
}

}  // namespace bootstrap::analysis
