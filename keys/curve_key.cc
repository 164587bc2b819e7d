#include "pong/keys/curve_key.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zmq.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

namespace pong::keys {
namespace {

constexpr std::string_view kZ85Alphabet =
    "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";

std::string_view Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

// A line's content without surrounding blanks; empty for a blank line or a comment. '#' is a
// Z85 character, so a line that is a whole key is a key even when it starts with '#'.
std::string_view Content(std::string_view line) {
  const std::string_view content = Trim(line);
  if (content.starts_with('#') && !IsZ85Key(content)) return {};
  return content;
}

// The keys of a file of keys, one per line.
p2p::Status ReadKeyLines(const std::filesystem::path& path, std::set<std::string>& keys) {
  std::ifstream in(path);
  if (!in) {
    return p2p::InvalidArgument(
        fmt::format("cannot read the key file '{}': {}", path.string(), std::strerror(errno)));
  }
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string_view key = Content(line);
    if (key.empty()) continue;
    if (!IsZ85Key(key)) {
      return p2p::InvalidArgument(
          fmt::format("'{}' line {} is not a Z85 public key (40 characters, as pong-keygen "
                      "writes to PREFIX.pub)",
                      path.string(), number));
    }
    keys.emplace(key);
  }
  return p2p::Status::Ok();
}

}  // namespace

bool IsZ85Key(std::string_view text) {
  return text.size() == kZ85KeyLength && std::all_of(text.begin(), text.end(), [](char c) {
           return kZ85Alphabet.find(c) != std::string_view::npos;
         });
}

p2p::Result<std::string> ReadKeyFile(const std::string& path, std::string_view what) {
  std::ifstream in(path);
  if (!in) {
    return p2p::InvalidArgument(
        fmt::format("cannot read the {} file '{}': {}", what, path, std::strerror(errno)));
  }
  std::string line;
  while (std::getline(in, line)) {
    const std::string_view key = Content(line);
    if (key.empty()) continue;
    if (!IsZ85Key(key)) break;
    return std::string(key);
  }
  return p2p::InvalidArgument(
      fmt::format("the {} file '{}' holds no Z85 key (40 characters on one line, as pong-keygen "
                  "writes them)",
                  what, path));
}

p2p::Result<std::string> ReadSecretKeyFile(const std::string& path, std::string_view what) {
  const std::filesystem::path file(path);
  if (file.extension() == ".pub") {
    return p2p::InvalidArgument(fmt::format(
        "the {} file '{}' is a public key file (pong-keygen PREFIX writes the public key to "
        "PREFIX.pub, for the other side): give the secret key, '{}'",
        what, path, std::filesystem::path(file).replace_extension(".key").string()));
  }
  auto key = ReadKeyFile(path, what);
  if (!key.ok()) return key;
  const std::string public_file = std::filesystem::path(file).replace_extension(".pub").string();
  std::error_code ec;
  if (!std::filesystem::exists(public_file, ec)) return key;
  auto beside = ReadKeyFile(public_file, "public key");
  if (!beside.ok()) return key;  // not a key file: nothing to compare with
  if (*key == *beside) {
    return p2p::InvalidArgument(fmt::format(
        "the {} file '{}' holds the public key of '{}': give the secret key of that pair "
        "(pong-keygen PREFIX writes it to PREFIX.key, mode 0600)",
        what, path, public_file));
  }
  auto public_key = PublicKeyOf(*key);
  if (!public_key.ok() || *public_key != *beside) {
    return p2p::InvalidArgument(fmt::format(
        "the {} file '{}' is not the secret key of the public key in '{}' beside it: the two "
        "files are of different pairs; give the PREFIX.key of the pair whose PREFIX.pub the "
        "other side has",
        what, path, public_file));
  }
  return key;
}

p2p::Result<std::string> PublicKeyOf(const std::string& secret_key) {
  char public_key[kZ85KeyLength + 1] = {};
  if (!IsZ85Key(secret_key) || zmq_curve_public(public_key, secret_key.c_str()) != 0) {
    return p2p::InvalidArgument(
        "not a Z85 CURVE secret key (40 characters, PREFIX.key of "
        "pong-keygen)");
  }
  return std::string(public_key);
}

p2p::Result<std::set<std::string>> ReadAuthorizedKeys(const std::string& path) {
  std::set<std::string> keys;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(path, ec)) {
      if (entry.path().extension() == ".pub") files.push_back(entry.path());
    }
    if (ec) {
      return p2p::InvalidArgument(
          fmt::format("cannot list the authorized keys directory '{}': {}", path, ec.message()));
    }
    std::sort(files.begin(), files.end());
    for (const auto& file : files) {
      if (auto s = ReadKeyLines(file, keys); !s.ok()) return s;
    }
  } else if (auto s = ReadKeyLines(path, keys); !s.ok()) {
    return s;
  }
  if (keys.empty()) {
    return p2p::InvalidArgument(
        fmt::format("'{}' holds no public keys: no client could connect; add the PREFIX.pub "
                    "of each client's pong-keygen pair (one per line, or one *.pub file each "
                    "in a directory)",
                    path));
  }
  return keys;
}

p2p::Result<KeyPair> GenerateKeyPair() {
  char public_key[kZ85KeyLength + 1] = {};
  char secret_key[kZ85KeyLength + 1] = {};
  if (zmq_curve_keypair(public_key, secret_key) != 0) {
    return p2p::Unavailable(
        fmt::format("cannot generate a CURVE key pair: {} (is libzmq built "
                    "with CURVE?)",
                    zmq_strerror(zmq_errno())));
  }
  return KeyPair{public_key, secret_key};
}

p2p::Status WriteKeyPair(const std::string& prefix, const KeyPair& pair) {
  const auto write = [](const std::string& path, const std::string& text,
                        mode_t mode) -> p2p::Status {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, mode);
    if (fd < 0) {
      return p2p::InvalidArgument(fmt::format("cannot create '{}': {}{}", path,
                                              std::strerror(errno),
                                              errno == EEXIST ? " (keys are never overwritten; "
                                                                "pick another PREFIX)"
                                                              : ""));
    }
    const std::string line = text + "\n";
    const bool ok = ::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size());
    const bool closed = ::close(fd) == 0;
    if (!ok || !closed) {
      return p2p::InvalidArgument(fmt::format("cannot write '{}': {}", path, std::strerror(errno)));
    }
    return p2p::Status::Ok();
  };
  if (auto s = write(prefix + ".key", pair.secret_key, 0600); !s.ok()) return s;
  return write(prefix + ".pub", pair.public_key, 0644);
}

}  // namespace pong::keys
