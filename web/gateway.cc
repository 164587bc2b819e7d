#include "web/gateway.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <charconv>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string_view>
#include <thread>

#include "web/experiment_watcher.h"
#include "web/feed_hub.h"
#include "web/page_assets.h"
#include "web/viewer_command.h"
#include "web/viewer_queue.h"
#include "web/world_control.h"
#include "web/world_directory.h"

namespace pong::web {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
namespace ssl = net::ssl;
using TlsStream = beast::ssl_stream<beast::tcp_stream>;

template <class Stream>
constexpr bool kTls = !std::is_same_v<Stream, beast::tcp_stream>;

namespace {

// Requests are small (a GET); anything larger is refused before it is buffered.
constexpr size_t kMaxRequestHeaderBytes = size_t{8} * 1024;
constexpr size_t kMaxRequestBodyBytes = 1024;
// WebSocket messages above this are cut off by Beast itself (the connection is failed with
// close code 1009, "message too big", without reading the rest); between kMaxCommandBytes and
// this, pong-web reads the message and answers with an error message first.
constexpr size_t kMaxWebSocketMessageBytes = size_t{1024} * 1024;

// Beast's string views (boost::string_view in Boost 1.74) as std::string_view.
template <typename View>
std::string_view Std(const View& view) {
  return {view.data(), view.size()};
}

std::string_view PathOf(std::string_view target) { return target.substr(0, target.find('?')); }

// The host part of a Host header ("localhost:8080" -> "localhost", "[::1]:80" -> "::1").
std::string_view HostName(std::string_view host) {
  if (host.starts_with('[')) return host.substr(1, host.find(']') - 1);
  return host.substr(0, host.find(':'));
}

bool IsLoopbackName(std::string_view name) {
  if (name == "localhost" || name == "::1") return true;
  boost::system::error_code error;
  const auto address = net::ip::make_address(std::string(name), error);
  return !error && address.is_loopback();
}

// Equal texts, compared in a time that does not depend on where they differ.
bool SameSecret(std::string_view a, std::string_view b) {
  unsigned difference = a.size() == b.size() ? 0u : 1u;
  for (size_t i = 0; i < a.size(); ++i) {
    difference |=
        static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(i < b.size() ? b[i] : 0);
  }
  return difference == 0;
}

// The value of `name` in a Cookie header, or of the query parameter `name` in a target.
std::string_view CookieValue(std::string_view cookies, std::string_view name) {
  while (!cookies.empty()) {
    const size_t end = cookies.find(';');
    std::string_view pair = cookies.substr(0, end);
    while (pair.starts_with(' ')) pair.remove_prefix(1);
    if (pair.starts_with(name) && pair.substr(name.size()).starts_with('=')) {
      return pair.substr(name.size() + 1);
    }
    if (end == std::string_view::npos) break;
    cookies.remove_prefix(end + 1);
  }
  return {};
}

std::string_view QueryValue(std::string_view target, std::string_view name) {
  const size_t query = target.find('?');
  if (query == std::string_view::npos) return {};
  std::string_view rest = target.substr(query + 1);
  while (!rest.empty()) {
    const size_t end = rest.find('&');
    const std::string_view pair = rest.substr(0, end);
    if (pair.starts_with(name) && pair.substr(name.size()).starts_with('=')) {
      return pair.substr(name.size() + 1);
    }
    if (end == std::string_view::npos) break;
    rest.remove_prefix(end + 1);
  }
  return {};
}

constexpr std::string_view kTokenCookie = "pong_web_token";

}  // namespace

// What the gateway's state knows of a viewer, whatever its transport.
class Viewer : public FrameSink {
 public:
  virtual nlohmann::json Stats() const = 0;
};

struct Gateway::State {
  explicit State(GatewayOptions gateway_options)
      : options(std::move(gateway_options)),
        hub(options.servers, options.streams, options.telemetry, options.client),
        directory(options.servers, options.streams, options.client, options.list_interval) {
    for (const auto& dir : options.experiments) experiments.emplace_back(dir);
    if (options.allow_control) control.emplace(options.servers, options.client);
  }

  // Destroyed in reverse: the directory and the hub (whose feeds post to `io`) before `io`.
  GatewayOptions options;
  net::io_context io{1};
  tcp::acceptor acceptor{io};
  std::thread thread;
  // The I/O thread's alone: no lock.
  uint64_t next_viewer_id = 1;
  std::map<uint64_t, std::weak_ptr<Viewer>> viewers;
  uint64_t closed_sent = 0;
  uint64_t closed_dropped = 0;
  uint64_t bad_commands = 0;
  uint64_t bad_requests = 0;
  std::vector<ExperimentWatcher> experiments;
  std::chrono::steady_clock::time_point experiments_read{};
  uint64_t next_play_seed = 1;  // the worlds pages create: seeds 1, 2, ... in order
  FeedHub hub;
  WorldDirectory directory;
  std::optional<WorldControl> control;  // with allow_control
  std::optional<ssl::context> tls;      // with a TLS certificate

  std::string WorldsJson() const;
  std::string StatsJson() const;
  // The experiments as they are now: their directories are read again at most every 250 ms.
  std::vector<ExperimentWatcher>& FreshExperiments();
};

// One browser's WebSocket: its commands in, its watched worlds' frames out through a
// ViewerQueue. Runs on the I/O thread but for Offer, which the feeds call.
// `Stream` is beast::tcp_stream, or beast::ssl_stream of one with --tls-cert.
template <class Stream>
class ViewerSession : public Viewer, public std::enable_shared_from_this<ViewerSession<Stream>> {
 public:
  using std::enable_shared_from_this<ViewerSession<Stream>>::shared_from_this;
  using std::enable_shared_from_this<ViewerSession<Stream>>::weak_from_this;

  ViewerSession(Stream stream, Gateway::State& state)
      : ws_(std::move(stream)), state_(state), queue_(state.options.viewer_queue_frames) {}

  void Run(http::request<http::string_body> request) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& response) { response.set(http::field::server, "pong-web"); }));
    ws_.read_message_max(kMaxWebSocketMessageBytes);
    ws_.async_accept(request,
                     beast::bind_front_handler(&ViewerSession::OnAccept, shared_from_this()));
  }

  void Offer(WorldRef world, std::shared_ptr<const std::string> frame_message) override {
    Queue({std::move(frame_message), false, true, world});
  }

  void OfferText(std::shared_ptr<const std::string> text) override {
    Queue({std::move(text), true, true});
  }

  void Queue(OutgoingMessage message) {
    if (queue_.Push(std::move(message))) {
      net::post(ws_.get_executor(), [self = shared_from_this()] { self->WriteNext(); });
    }
  }

  nlohmann::json Stats() const override {
    nlohmann::json watching = nlohmann::json::array();
    for (const auto& world : watched_) {
      watching.push_back({{"source", world.source}, {"world", std::to_string(world.world_id)}});
    }
    return {{"id", id_},       {"sent", queue_.popped()},         {"dropped", queue_.dropped()},
            {"acks", acking_}, {"in_flight", queue_.in_flight()}, {"watching", watching}};
  }

 private:
  void OnAccept(beast::error_code error) {
    if (error) return;
    id_ = state_.next_viewer_id++;
    state_.viewers[id_] = weak_from_this();
    SendText({{"type", "hello"},
              {"viewer", id_},
              {"max_watched", state_.options.max_watched_per_viewer},
              {"queue_frames", state_.options.viewer_queue_frames},
              {"ack_window", state_.options.ack_window_frames},
              {"allow_control", state_.options.allow_control},
              {"max_command_bytes", kMaxCommandBytes}});
    Read();
  }

  void Read() {
    ws_.async_read(read_buffer_,
                   beast::bind_front_handler(&ViewerSession::OnRead, shared_from_this()));
  }

  void OnRead(beast::error_code error, size_t /*bytes*/) {
    if (error) {
      Finish();
      return;
    }
    const std::string text = beast::buffers_to_string(read_buffer_.data());
    read_buffer_.consume(read_buffer_.size());
    if (!ws_.got_text()) {
      Refuse(
          "bad command: a binary message; commands are JSON text such as "
          R"({"cmd": "watch", "world": "<id>", "source": 0})");
      return;
    }
    auto command = ParseViewerCommand(text, static_cast<int>(state_.options.streams.size()));
    if (!command.ok()) {
      Refuse(command.status().message());
      return;
    }
    if (command->kind == ViewerCommand::Kind::kAck) {
      Ack(command->frames);
      return;
    }
    const WorldRef world = command->world;
    const std::string id = std::to_string(world.world_id);
    if (command->controls()) {
      Control(*command);
      return;
    }
    if (command->kind == ViewerCommand::Kind::kWatch) {
      if (!watched_.contains(world)) {
        if (watched_.size() >= state_.options.max_watched_per_viewer) {
          Refuse(
              fmt::format("bad command: already watching {} worlds, the most one page may; "
                          "unwatch one first",
                          watched_.size()));
          return;
        }
        watched_.insert(world);
        state_.hub.Watch(world, shared_from_this());
      }
    } else if (watched_.erase(world) > 0) {
      state_.hub.Unwatch(world, this);
    }
    UpdateWindow();
    SendText({{"type", "ok"},
              {"cmd", CommandName(command->kind)},
              {"world", id},
              {"source", world.source}});
    Read();
  }

  // An ack (no reply): the first one puts the viewer under the window.
  void Ack(uint64_t frames) {
    auto start = queue_.Ack(frames);
    if (!start.ok()) {
      Refuse("bad command: " + start.status().message());
      return;
    }
    if (!acking_) {
      acking_ = true;
      UpdateWindow();
    } else if (*start) {
      WriteNext();
    }
    Read();
  }

  // The window of a viewer that acks: ack_window_frames per watched world.
  void UpdateWindow() {
    if (!acking_ || state_.options.ack_window_frames == 0) return;
    const size_t worlds = std::max<size_t>(1, watched_.size());
    if (queue_.SetWindow(state_.options.ack_window_frames * worlds)) WriteNext();
  }

  // create and act (--allow-control): run by the WorldControl's thread, their outcome posted
  // back to this socket's.
  void Control(const ViewerCommand& command) {
    if (!state_.control) {
      Refuse(fmt::format(
          "bad command: \"{}\" controls a world, and this gateway was started without "
          "--allow-control, so a page may only watch (start pong-web with --allow-control to "
          "play)",
          CommandName(command.kind)));
      return;
    }
    const WorldRef world = command.world;
    if (command.kind == ViewerCommand::Kind::kCreate) {
      if (owned_.size() + creating_ >= state_.options.max_played_per_viewer) {
        Refuse(fmt::format("bad command: this page already plays {} worlds, the most it may",
                           state_.options.max_played_per_viewer));
        return;
      }
      ++creating_;
      state_.control->Create(world.source, command.tick_rate_hz, state_.next_play_seed++,
                             [self = shared_from_this(), source = world.source,
                              rate = command.tick_rate_hz](p2p::Result<uint64_t> id) {
                               net::post(self->ws_.get_executor(),
                                         [self, source, rate, id = std::move(id)] {
                                           self->OnCreated(source, rate, id);
                                         });
                             });
    } else {
      if (!owned_.contains(world)) {
        Refuse(fmt::format(
            "bad command: world {} of source {} was not created by this page; a page plays "
            "only the worlds it created",
            world.world_id, world.source));
        return;
      }
      state_.control->Act(
          world, command.action, [self = shared_from_this(), world](const p2p::Status& status) {
            if (status.ok()) return;
            net::post(self->ws_.get_executor(), [self, world, status] {
              self->SendText(
                  {{"type", "error"},
                   {"message", fmt::format("world {}: {}", world.world_id, status.message())}});
            });
          });
    }
    Read();
  }

  void OnCreated(int source, double tick_rate_hz, const p2p::Result<uint64_t>& id) {
    --creating_;
    if (!id.ok()) {
      if (!finished_) {
        SendText({{"type", "error"},
                  {"message", fmt::format("cannot create a world: {}", id.status().message())}});
      }
      return;
    }
    const WorldRef world{.source = source, .world_id = *id};
    if (finished_) {
      state_.control->Close(world);
      return;
    }
    owned_.insert(world);
    if (!watched_.contains(world) && watched_.size() < state_.options.max_watched_per_viewer) {
      watched_.insert(world);
      state_.hub.Watch(world, shared_from_this());
      UpdateWindow();
    }
    SendText({{"type", "created"},
              {"world", std::to_string(world.world_id)},
              {"source", source},
              {"tick_rate_hz", tick_rate_hz}});
  }

  // Bad input: the error goes out as a text message, then the socket is closed (policy
  // violation); the gateway serves on.
  void Refuse(const std::string& message) {
    ++state_.bad_commands;
    SendText({{"type", "error"}, {"message", message}});
    closing_ = true;
    queue_.Close();
  }

  void SendText(const nlohmann::json& message) {
    if (queue_.Push({std::make_shared<const std::string>(message.dump()), true, false})) {
      WriteNext();
    }
  }

  void WriteNext() {
    auto next = queue_.Pop();
    if (!next) {
      if (closing_ && !closed_) {
        closed_ = true;
        ws_.async_close(websocket::close_reason(websocket::close_code::policy_error, "bad command"),
                        [self = shared_from_this()](beast::error_code) {});
      }
      return;
    }
    ws_.text(next->text);
    ws_.async_write(net::buffer(*next->bytes), [self = shared_from_this(), keep = next->bytes](
                                                   beast::error_code error, size_t) {
      if (error) {
        self->queue_.Close();
        return;
      }
      self->WriteNext();
    });
  }

  // The socket is done (closed by either side, or failed): leave every feed.
  void Finish() {
    finished_ = true;
    for (const auto& world : owned_) state_.control->Close(world);
    owned_.clear();
    queue_.Close();
    for (const auto& world : watched_) state_.hub.Unwatch(world, this);
    watched_.clear();
    if (id_ != 0 && state_.viewers.erase(id_) > 0) {
      state_.closed_sent += queue_.popped();
      state_.closed_dropped += queue_.dropped();
    }
  }

  websocket::stream<Stream> ws_;
  Gateway::State& state_;
  ViewerQueue queue_;
  beast::flat_buffer read_buffer_;
  std::set<WorldRef> watched_;
  std::set<WorldRef> owned_;  // created by this page (--allow-control), closed when it goes
  size_t creating_ = 0;       // creates not answered yet
  bool acking_ = false;       // sent an ack: frames to it are held by the window
  bool finished_ = false;
  uint64_t id_ = 0;
  bool closing_ = false;
  bool closed_ = false;
};

// One HTTP connection: GET requests answered in order, or the upgrade to a ViewerSession.
// Over TLS (`Stream` a beast::ssl_stream) the handshake comes first.
template <class Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  using std::enable_shared_from_this<HttpSession<Stream>>::shared_from_this;

  template <class... Args>
  explicit HttpSession(Gateway::State& state, Args&&... stream_args)
      : stream_(std::forward<Args>(stream_args)...), state_(state) {}

  void Start() {
    if constexpr (kTls<Stream>) {
      beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(30));
      stream_.async_handshake(ssl::stream_base::server,
                              [self = shared_from_this()](beast::error_code error) {
                                if (!error) self->Read();
                              });
    } else {
      Read();
    }
  }

  void Read() {
    parser_.emplace();
    parser_->header_limit(kMaxRequestHeaderBytes);
    parser_->body_limit(kMaxRequestBodyBytes);
    beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&HttpSession::OnRead, shared_from_this()));
  }

 private:
  void OnRead(beast::error_code error, size_t /*bytes*/) {
    if (error == http::error::end_of_stream) {
      beast::get_lowest_layer(stream_).socket().shutdown(tcp::socket::shutdown_send, error);
      return;
    }
    if (error) {
      if (error.category() == http::make_error_code(http::error::bad_target).category()) {
        ++state_.bad_requests;
        Send(Plain(http::status::bad_request, 11,
                   fmt::format("bad HTTP request: {}\n", error.message()), false));
      }
      return;
    }
    auto request = parser_->release();
    const std::string_view host = Std(request[http::field::host]);
    if (state_.options.listen.loopback && !IsLoopbackName(HostName(host))) {
      // A loopback gateway answers loopback names only: a page of another site whose name
      // resolves to 127.0.0.1 (DNS rebinding) gets nothing.
      ++state_.bad_requests;
      Send(Plain(http::status::forbidden, request.version(),
                 "this gateway listens on loopback: open it as http://127.0.0.1:PORT/ or "
                 "http://localhost:PORT/\n",
                 false));
      return;
    }
    const std::string& token = state_.options.token;
    bool token_in_query = false;
    if (!token.empty()) {
      std::string_view bearer = Std(request[http::field::authorization]);
      const bool by_header = bearer.starts_with("Bearer ") && SameSecret(bearer.substr(7), token);
      const bool by_cookie =
          SameSecret(CookieValue(Std(request[http::field::cookie]), kTokenCookie), token);
      token_in_query = SameSecret(QueryValue(Std(request.target()), "token"), token);
      if (!by_header && !by_cookie && !token_in_query) {
        ++state_.bad_requests;
        Send(Plain(http::status::unauthorized, request.version(),
                   fmt::format("this gateway needs its access token (the --token-file's): open "
                               "{}://{}/?token=TOKEN once, or send Authorization: Bearer "
                               "TOKEN\n",
                               kTls<Stream> ? "https" : "http", host.substr(0, 200)),
                   false));
        return;
      }
    }
    if (websocket::is_upgrade(request)) {
      const std::string_view origin = Std(request[http::field::origin]);
      if (PathOf(Std(request.target())) != "/ws") {
        Send(Plain(http::status::not_found, request.version(), "the WebSocket is at /ws\n", false));
        return;
      }
      if (!origin.empty() &&
          origin != fmt::format("{}://{}", kTls<Stream> ? "https" : "http", host)) {
        ++state_.bad_requests;
        Send(Plain(http::status::forbidden, request.version(),
                   fmt::format("a page from {} may not use this gateway's WebSocket\n", origin),
                   false));
        return;
      }
      beast::get_lowest_layer(stream_).expires_never();
      std::make_shared<ViewerSession<Stream>>(std::move(stream_), state_)->Run(std::move(request));
      return;
    }
    auto response = Answer(request);
    if (token_in_query) {
      // The page's later requests and its WebSocket carry the token as this cookie.
      response.set(http::field::set_cookie,
                   fmt::format("{}={}; Path=/; HttpOnly; SameSite=Strict{}", kTokenCookie, token,
                               kTls<Stream> ? "; Secure" : ""));
    }
    Send(std::move(response));
  }

  static http::response<http::string_body> Plain(http::status status, unsigned version,
                                                 std::string body, bool keep_alive,
                                                 std::string_view type =
                                                     "text/plain; "
                                                     "charset=utf-8") {
    http::response<http::string_body> response{status, version};
    response.set(http::field::server, "pong-web");
    response.set(http::field::content_type, std::string(type));
    response.set(http::field::cache_control, "no-store");
    response.set("X-Content-Type-Options", "nosniff");
    response.body() = std::move(body);
    response.keep_alive(keep_alive);
    response.prepare_payload();
    return response;
  }

  http::response<http::string_body> Answer(const http::request<http::string_body>& request) {
    const bool keep = request.keep_alive();
    if (request.method() != http::verb::get) {
      return Plain(http::status::method_not_allowed, request.version(),
                   "pong-web answers GET only\n", keep);
    }
    std::string_view path = PathOf(Std(request.target()));
    if (path == "/") path = "/index.html";
    if (path == "/api/worlds") {
      return Plain(http::status::ok, request.version(), state_.WorldsJson(), keep,
                   "application/json");
    }
    if (path == "/api/stats") {
      return Plain(http::status::ok, request.version(), state_.StatsJson(), keep,
                   "application/json");
    }
    if (path == "/api/experiments") {
      std::string json = "{\"experiments\": [";
      for (const auto& experiment : state_.FreshExperiments()) {
        if (json.back() != '[') json += ", ";
        json += experiment.Json();
      }
      return Plain(http::status::ok, request.version(), json + "]}", keep, "application/json");
    }
    if (path.starts_with("/api/experiments/")) return ExperimentCsv(request, path);
    if (const PageAsset* asset = FindPageAsset(path)) {
      auto response = Plain(http::status::ok, request.version(), std::string(asset->body), keep,
                            asset->content_type);
      // The page loads nothing from elsewhere, and may connect only to this gateway.
      response.set("Content-Security-Policy",
                   "default-src 'self'; img-src 'self' blob: data:; frame-ancestors 'none'");
      return response;
    }
    return Plain(http::status::not_found, request.version(),
                 fmt::format("nothing at {}; the page is /\n", path.substr(0, 200)), keep);
  }

  // /api/experiments/N/rows.csv (every row read, trials.csv's layout) and
  // /api/experiments/N/curves.csv (the curves drawn), as downloads.
  http::response<http::string_body> ExperimentCsv(const http::request<http::string_body>& request,
                                                  std::string_view path) {
    const bool keep = request.keep_alive();
    std::string_view rest = path.substr(std::string_view("/api/experiments/").size());
    size_t index = 0;
    const auto [end, error] = std::from_chars(rest.data(), rest.data() + rest.size(), index);
    const std::string_view file =
        error == std::errc() ? rest.substr(static_cast<size_t>(end - rest.data())) : "";
    auto& experiments = state_.FreshExperiments();
    if ((file != "/rows.csv" && file != "/curves.csv") || index >= experiments.size()) {
      return Plain(http::status::not_found, request.version(),
                   fmt::format("nothing at {}; an experiment's data is "
                               "/api/experiments/N/rows.csv or /api/experiments/N/curves.csv, N "
                               "from 0 to {} (one per --experiment)\n",
                               path.substr(0, 200), static_cast<int>(experiments.size()) - 1),
                   keep);
    }
    const auto& experiment = experiments[index];
    const bool rows = file == "/rows.csv";
    auto response = Plain(http::status::ok, request.version(),
                          rows ? experiment.RowsCsv() : experiment.CurvesCsv(), keep,
                          "text/csv; charset=utf-8");
    const std::string name =
        experiment.experiment().empty() ? "experiment" : experiment.experiment();
    response.set(
        http::field::content_disposition,
        fmt::format("attachment; filename=\"{}-{}{}\"", name, rows ? "rows" : "curves", ".csv"));
    return response;
  }

  void Send(http::response<http::string_body> response) {
    auto held = std::make_shared<http::response<http::string_body>>(std::move(response));
    http::async_write(stream_, *held,
                      [self = shared_from_this(), held](beast::error_code error, size_t) {
                        if (error) return;
                        if (held->need_eof()) {
                          beast::get_lowest_layer(self->stream_)
                              .socket()
                              .shutdown(tcp::socket::shutdown_send, error);
                          return;
                        }
                        self->Read();
                      });
  }

  Stream stream_;
  Gateway::State& state_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

std::string Gateway::State::WorldsJson() const {
  nlohmann::json sources = nlohmann::json::array();
  nlohmann::json worlds = nlohmann::json::array();
  const auto snapshot = directory.Snapshot();
  for (size_t i = 0; i < snapshot.size(); ++i) {
    const auto& source = snapshot[i];
    sources.push_back(
        {{"server", source.server}, {"stream", source.stream}, {"error", source.error}});
    for (const auto& w : source.worlds) {
      nlohmann::json entry = {{"source", i},
                              {"id", std::to_string(w.world_id())},
                              {"episode", w.episode()},
                              {"step", w.step()},
                              {"tick_rate_hz", w.tick_rate_hz()},
                              {"mode", w.tick_rate_hz() > 0 ? "real time" : "lock-step"},
                              {"idle_seconds", w.idle_seconds()}};
      if (const auto size = hub.FrameSize({static_cast<int>(i), w.world_id()})) {
        entry["width"] = size->first;
        entry["height"] = size->second;
      }
      worlds.push_back(std::move(entry));
    }
  }
  return nlohmann::json{
      {"sources", sources}, {"worlds", worlds}, {"max_watched", options.max_watched_per_viewer}}
      .dump();
}

std::string Gateway::State::StatsJson() const {
  nlohmann::json list = nlohmann::json::array();
  uint64_t sent = closed_sent;
  uint64_t dropped = closed_dropped;
  for (const auto& [id, weak] : viewers) {
    if (const auto viewer = weak.lock()) {
      auto stats = viewer->Stats();
      sent += stats["sent"].get<uint64_t>();
      dropped += stats["dropped"].get<uint64_t>();
      list.push_back(std::move(stats));
    }
  }
  return nlohmann::json{{"viewers", list},
                        {"messages_sent", sent},
                        {"frames_dropped", dropped},
                        {"frames_received", hub.frames_received()},
                        {"bad_frames", hub.bad_frames()},
                        {"telemetry_received", hub.telemetry_received()},
                        {"truth_received", hub.truth_received()},
                        {"feeds", hub.feeds()},
                        {"bad_commands", bad_commands},
                        {"bad_requests", bad_requests}}
      .dump();
}

std::vector<ExperimentWatcher>& Gateway::State::FreshExperiments() {
  const auto now = std::chrono::steady_clock::now();
  if (now - experiments_read >= std::chrono::milliseconds(250)) {
    experiments_read = now;
    for (auto& experiment : experiments) experiment.Refresh();
  }
  return experiments;
}

namespace {

void Accept(Gateway::State& state) {
  state.acceptor.async_accept([&state](beast::error_code error, tcp::socket socket) {
    if (error == net::error::operation_aborted) return;
    if (!error) {
      // Frames go out as they come: Nagle's algorithm would hold a frame's last segment back
      // until the browser acknowledges the one before, which it may delay by 40 ms.
      beast::error_code ignored;
      socket.set_option(tcp::no_delay(true), ignored);
      if (state.tls) {
        std::make_shared<HttpSession<TlsStream>>(state, std::move(socket), *state.tls)->Start();
      } else {
        std::make_shared<HttpSession<beast::tcp_stream>>(state, std::move(socket))->Start();
      }
    }
    Accept(state);
  });
}

}  // namespace

p2p::Result<std::unique_ptr<Gateway>> Gateway::Start(GatewayOptions options) {
  if (options.servers.empty()) return p2p::InvalidArgument("pong-web needs a --server");
  if (options.servers.size() != options.streams.size()) {
    return p2p::InvalidArgument(
        fmt::format("{} --server but {} --stream: give each server its stream, in the same order",
                    options.servers.size(), options.streams.size()));
  }
  if (options.tls_cert_file.empty() != options.tls_key_file.empty()) {
    return p2p::InvalidArgument("TLS needs both --tls-cert and --tls-key");
  }
  auto state = std::make_unique<State>(std::move(options));
  if (!state->options.tls_cert_file.empty()) {
    auto& tls = state->tls.emplace(ssl::context::tls_server);
    tls.set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 |
                    ssl::context::no_sslv3 | ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1);
    beast::error_code tls_error;
    tls.use_certificate_chain_file(state->options.tls_cert_file, tls_error);
    if (tls_error) {
      return p2p::InvalidArgument(
          fmt::format("--tls-cert {}: {}", state->options.tls_cert_file, tls_error.message()));
    }
    tls.use_private_key_file(state->options.tls_key_file, ssl::context::pem, tls_error);
    if (tls_error) {
      return p2p::InvalidArgument(
          fmt::format("--tls-key {}: {} (a PEM private key of the "
                      "certificate)",
                      state->options.tls_key_file, tls_error.message()));
    }
  }
  const auto& listen = state->options.listen;
  beast::error_code error;
  const tcp::endpoint endpoint(net::ip::make_address(listen.host, error), listen.port);
  auto& acceptor = state->acceptor;
  if (!error) acceptor.open(endpoint.protocol(), error);
  if (!error) acceptor.set_option(net::socket_base::reuse_address(true), error);
  if (!error) acceptor.bind(endpoint, error);
  if (!error) acceptor.listen(net::socket_base::max_listen_connections, error);
  if (error) {
    return p2p::Unavailable(
        fmt::format("cannot listen on {}:{}: {}", listen.host, listen.port, error.message()));
  }
  Accept(*state);
  state->thread = std::thread([raw = state.get()] { raw->io.run(); });
  return std::unique_ptr<Gateway>(new Gateway(std::move(state)));
}

Gateway::Gateway(std::unique_ptr<State> state) : state_(std::move(state)) {}

Gateway::~Gateway() {
  state_->io.stop();
  state_->thread.join();
}

uint16_t Gateway::port() const { return state_->acceptor.local_endpoint().port(); }

}  // namespace pong::web
