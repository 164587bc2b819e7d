#include "client/src/curve_socket.h"

#include "pong/keys/curve_key.h"

namespace pong::client {

p2p::Status CheckCurveKeys(const std::string& server_public_key,
                           const std::string& client_secret_key) {
  if (server_public_key.empty() && client_secret_key.empty()) return p2p::Status::Ok();
  if (server_public_key.empty() || client_secret_key.empty()) {
    return p2p::InvalidArgument(
        "CURVE needs both keys: the server's public key (--server-public-key) and this "
        "client's secret key (--client-secret-key), or neither for a plain connection");
  }
  if (!keys::IsZ85Key(server_public_key)) {
    return p2p::InvalidArgument(
        "the server public key is not a Z85 key (40 characters, the "
        "PREFIX.pub pong-keygen wrote for the server)");
  }
  if (!keys::PublicKeyOf(client_secret_key).ok()) {
    return p2p::InvalidArgument(
        "the client secret key is not a Z85 key (40 characters, the "
        "PREFIX.key pong-keygen wrote for this client)");
  }
  return p2p::Status::Ok();
}

void ApplyCurveKeys(zmq::socket_t& socket, const std::string& server_public_key,
                    const std::string& client_secret_key) {
  if (server_public_key.empty()) return;
  socket.set(zmq::sockopt::curve_serverkey, server_public_key);
  socket.set(zmq::sockopt::curve_publickey, keys::PublicKeyOf(client_secret_key).value());
  socket.set(zmq::sockopt::curve_secretkey, client_secret_key);
}

}  // namespace pong::client
