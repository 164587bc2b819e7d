#pragma once

// CURVE keys (ZeroMQ RFC 26) as pong-server and its clients store them: Z85 text, 40
// characters for 32 bytes. A key file holds one key on its first line that is not blank or a
// comment (a line starting with `#` that is not itself a key: `#` is a Z85 character); pong-keygen
// writes PREFIX.key (the secret key, mode 0600) and PREFIX.pub (the public key). The server's
// authorized keys are a file of public keys, one per line, with comment lines, or a directory of
// *.pub files.

#include <set>
#include <string>
#include <string_view>

#include "pong/common/status.h"

namespace pong::keys {

// Length of a key in Z85 text.
inline constexpr size_t kZ85KeyLength = 40;

// Whether `text` is a key in Z85 text (40 characters of the Z85 alphabet).
bool IsZ85Key(std::string_view text);

// The key in the file at `path`. `what` names the key in messages ("server public key").
// kInvalidArgument saying which file and why when it cannot be read or holds no Z85 key.
p2p::Result<std::string> ReadKeyFile(const std::string& path, std::string_view what);

// The secret key in the file at `path`, as ReadKeyFile reads it, refusing what cannot be the
// secret key of a pong-keygen pair: a file named *.pub; a file whose key is the one in
// PREFIX.pub beside it (the public key, given for the secret one); and a key whose public key
// is not the one in PREFIX.pub beside it (two files of different pairs). Without PREFIX.pub
// beside it, any Z85 key is taken. kInvalidArgument naming the file and the file expected.
p2p::Result<std::string> ReadSecretKeyFile(const std::string& path, std::string_view what);

// The public key that belongs to `secret_key` (both Z85).
p2p::Result<std::string> PublicKeyOf(const std::string& secret_key);

// A file of Z85 public keys (one per line, `#` comments, blank lines ignored) or a directory
// whose *.pub files each hold one. kInvalidArgument naming the file and line of a bad key, or
// when there are no keys at all.
p2p::Result<std::set<std::string>> ReadAuthorizedKeys(const std::string& path);

struct KeyPair {
  std::string public_key;  // Z85
  std::string secret_key;  // Z85
};

// A new key pair from libzmq's CSPRNG (libsodium).
p2p::Result<KeyPair> GenerateKeyPair();

// Writes PREFIX.key (secret, created with mode 0600) and PREFIX.pub. Refuses to overwrite
// either file.
p2p::Status WriteKeyPair(const std::string& prefix, const KeyPair& pair);

}  // namespace pong::keys
