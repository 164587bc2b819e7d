#include "web/listen_address.h"

#include <fmt/format.h>

#include <boost/asio/ip/address.hpp>
#include <charconv>

namespace pong::web {

p2p::Result<ListenAddress> ParseListenAddress(std::string_view text) {
  const auto usage = [&](std::string_view what) {
    return p2p::InvalidArgument(fmt::format(
        "--listen {}: {}; give HOST:PORT, e.g. 127.0.0.1:8080 or [::1]:8080", text, what));
  };
  const size_t colon = text.rfind(':');
  if (colon == std::string_view::npos) return usage("no port");
  std::string_view host = text.substr(0, colon);
  const std::string_view port_text = text.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  unsigned port = 0;
  const auto [end, error] =
      std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (port_text.empty() || error != std::errc() || end != port_text.data() + port_text.size() ||
      port > 65535) {
    return usage("the port must be a number in [0, 65535]");
  }
  ListenAddress address{.host = std::string(host), .port = static_cast<uint16_t>(port)};
  if (host == "localhost") {
    address.host = "127.0.0.1";
    address.loopback = true;
    return address;
  }
  boost::system::error_code parse_error;
  const auto ip = boost::asio::ip::make_address(address.host, parse_error);
  if (parse_error) return usage("the host must be an IP address or localhost");
  address.loopback = ip.is_loopback();
  return address;
}

}  // namespace pong::web
