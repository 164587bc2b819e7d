#include "server/local_endpoint.h"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <optional>
#include <zmq.hpp>

namespace pong::server {
namespace {

constexpr std::string_view kTcp = "tcp://";

// Where the host of a tcp:// endpoint is in it, brackets included ("[::1]" of
// "tcp://[::1]:5555"); nullopt for another transport or no port.
struct HostSpan {
  size_t begin = 0;
  size_t size = 0;
};
std::optional<HostSpan> TcpHost(std::string_view endpoint) {
  if (!endpoint.starts_with(kTcp)) return std::nullopt;
  const auto colon = endpoint.rfind(':');
  if (colon < kTcp.size()) return std::nullopt;  // npos, or the colon of "tcp://"
  return HostSpan{kTcp.size(), colon - kTcp.size()};
}

// The host without the brackets of an IPv6 address.
std::string_view Unbracketed(std::string_view host) {
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    return host.substr(1, host.size() - 2);
  }
  return host;
}

}  // namespace

bool IsLocalEndpoint(std::string_view endpoint) {
  if (endpoint.starts_with("ipc://") || endpoint.starts_with("inproc://")) return true;
  const auto span = TcpHost(endpoint);  // none: pgm, epgm, ws, vmci are network transports
  if (!span) return false;
  const std::string host(Unbracketed(endpoint.substr(span->begin, span->size)));
  if (host == "localhost") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) {
    return (ntohl(v4.s_addr) >> 24) == 127;
  }
  in6_addr v6{};
  if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) {
    if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
  }
  return false;  // "*", an interface name or a host name: possibly reachable from the network
}

void Bind(zmq::socket_t& socket, const std::string& endpoint) {
  std::string bound = endpoint;
  if (const auto span = TcpHost(endpoint)) {
    const std::string_view host =
        Unbracketed(std::string_view(endpoint).substr(span->begin, span->size));
    if (host == "localhost") {
      bound.replace(span->begin, span->size, "127.0.0.1");
    } else if (host.find(':') != std::string_view::npos) {
      socket.set(zmq::sockopt::ipv6, true);
    }
  }
  socket.bind(bound);
}

}  // namespace pong::server
