#include "metrics/metrics_server.h"

#include <fmt/format.h>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <atomic>
#include <optional>
#include <thread>
#include <utility>

namespace pong::metrics {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket socket, const Registry& registry, const MetricsServerOptions& options,
          std::atomic<int>& connections)
      : stream_(std::move(socket)),
        registry_(registry),
        options_(options),
        connections_(connections) {}
  ~Session() { --connections_; }

  void Read() {
    parser_.emplace();
    parser_->header_limit(static_cast<uint32_t>(options_.max_header_bytes));
    parser_->body_limit(0);
    stream_.expires_after(options_.timeout);
    http::async_read(
        stream_, buffer_, *parser_,
        [self = shared_from_this()](beast::error_code error, size_t) { self->OnRead(error); });
  }

 private:
  void OnRead(beast::error_code error) {
    if (error == http::error::end_of_stream || error == beast::error::timeout ||
        error == asio::error::operation_aborted) {
      Close();
      return;
    }
    if (error == http::error::header_limit) {
      Respond(http::status::request_header_fields_too_large,
              "request header over " + std::to_string(options_.max_header_bytes) + " bytes\n",
              false, 11);
      return;
    }
    if (error) {
      Respond(http::status::bad_request, "bad request: " + error.message() + "\n", false, 11);
      return;
    }
    const auto& request = parser_->get();
    const auto method = request.method();
    const std::string target(request.target());
    const bool keep_alive = request.keep_alive();
    const unsigned version = request.version();
    if (method != http::verb::get && method != http::verb::head) {
      Respond(http::status::method_not_allowed, "only GET and HEAD are served\n", false, version);
      return;
    }
    if (target != "/metrics" && target.rfind("/metrics?", 0) != 0) {
      Respond(http::status::not_found, "not found: metrics are at /metrics\n", keep_alive, version);
      return;
    }
    Respond(http::status::ok, registry_.Render(), keep_alive, version, method == http::verb::head);
  }

  void Respond(http::status status, std::string body, bool keep_alive, unsigned version,
               bool head = false) {
    response_ = {};
    response_.version(version);
    response_.result(status);
    response_.set(http::field::server, "pong-metrics");
    response_.set(http::field::content_type, status == http::status::ok
                                                 ? "text/plain; version=0.0.4; charset=utf-8"
                                                 : "text/plain; charset=utf-8");
    if (status == http::status::method_not_allowed) response_.set(http::field::allow, "GET, HEAD");
    response_.keep_alive(keep_alive);
    const size_t length = body.size();
    if (!head) response_.body() = std::move(body);
    response_.content_length(length);
    stream_.expires_after(options_.timeout);
    http::async_write(stream_, response_,
                      [self = shared_from_this(), keep_alive](beast::error_code error, size_t) {
                        if (error || !keep_alive) {
                          self->Close();
                        } else {
                          self->Read();
                        }
                      });
  }

  void Close() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream_.socket().close(ignored);
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::empty_body>> parser_;
  http::response<http::string_body> response_;
  const Registry& registry_;
  const MetricsServerOptions& options_;
  std::atomic<int>& connections_;
};

}  // namespace

struct MetricsServer::Impl {
  Impl(const Registry& r, MetricsServerOptions o) : registry(r), options(std::move(o)) {}

  void Accept() {
    acceptor.async_accept([this](beast::error_code error, tcp::socket socket) {
      if (error) {
        if (error != asio::error::operation_aborted) Accept();
        return;
      }
      if (connections.load() >= options.max_connections) {
        beast::error_code ignored;
        socket.close(ignored);
      } else {
        ++connections;
        std::make_shared<Session>(std::move(socket), registry, options, connections)->Read();
      }
      Accept();
    });
  }

  const Registry& registry;
  MetricsServerOptions options;
  std::atomic<int> connections{0};  // before io: sessions it destroys count down here
  asio::io_context io{1};
  tcp::acceptor acceptor{io};
  std::string host;
  std::thread thread;
};

p2p::Result<std::unique_ptr<MetricsServer>> MetricsServer::Start(
    const Registry& registry, const MetricsServerOptions& options) {
  const size_t colon = options.address.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    return p2p::InvalidArgument("metrics address '" + options.address +
                                "' is not HOST:PORT, e.g. 127.0.0.1:9464");
  }
  std::string host = options.address.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  const std::string port_text = options.address.substr(colon + 1);
  unsigned long port = 0;
  try {
    size_t used = 0;
    port = std::stoul(port_text, &used);
    if (used != port_text.size() || port > 65535) throw std::out_of_range("port");
  } catch (const std::exception&) {
    return p2p::InvalidArgument("metrics address '" + options.address +
                                "' has no port 0..65535 after the ':'");
  }
  beast::error_code error;
  const auto address = asio::ip::make_address(host, error);
  if (error) {
    return p2p::InvalidArgument("metrics address '" + options.address + "': '" + host +
                                "' is not an IP address");
  }
  if (!address.is_loopback() && !options.allow_remote) {
    return p2p::InvalidArgument("metrics address '" + options.address +
                                "' is not loopback: allow remote scrapes explicitly to serve it");
  }
  auto impl = std::make_unique<Impl>(registry, options);
  impl->host = host;
  const tcp::endpoint endpoint(address, static_cast<uint16_t>(port));
  impl->acceptor.open(endpoint.protocol(), error);
  if (!error) impl->acceptor.set_option(asio::socket_base::reuse_address(true), error);
  if (!error) impl->acceptor.bind(endpoint, error);
  if (!error) impl->acceptor.listen(asio::socket_base::max_listen_connections, error);
  if (error) {
    return p2p::Unavailable("cannot listen for metrics on " + options.address + ": " +
                            error.message());
  }
  impl->Accept();
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->io.run(); });
  return std::unique_ptr<MetricsServer>(new MetricsServer(std::move(impl)));
}

MetricsServer::MetricsServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

MetricsServer::~MetricsServer() {
  impl_->io.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

uint16_t MetricsServer::port() const { return impl_->acceptor.local_endpoint().port(); }

std::string MetricsServer::url() const {
  const bool v6 = impl_->host.find(':') != std::string::npos;
  return fmt::format("http://{}{}{}:{}/metrics", v6 ? "[" : "", impl_->host, v6 ? "]" : "", port());
}

}  // namespace pong::metrics
