// pong-web: the live web view. An HTTP and WebSocket gateway that connects to pong-servers as
// an ordinary client and serves one page: the worlds open on them, and any of them watched live
// (docs/WEB.md). Its command line follows pong-view's.

#include <fmt/format.h>
#include <signal.h>
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "client/flags/curve_key_flags.h"
#include "web/access_token.h"
#include "web/gateway.h"
#include "web/listen_address.h"
#include "web/log.h"

int main(int argc, char** argv) try {
  std::vector<std::string> servers;
  std::vector<std::string> streams;
  std::vector<std::string> telemetry;
  std::vector<std::string> experiments;
  std::string listen_text = "127.0.0.1:8080";
  bool insecure = false;
  bool allow_control = false;
  std::string tls_cert;
  std::string tls_key;
  std::string token_file;
  size_t queue_frames = 8;
  size_t ack_window = 2;
  std::string log_format = "text";

  CLI::App app{"pong-web: watch Pong worlds live in a browser"};
  app.add_option("--server", servers,
                 "Request endpoint of a pong-server, to list its worlds (repeatable; default "
                 "tcp://127.0.0.1:5555)");
  app.add_option("--stream", streams,
                 "Frame stream endpoint of the --server at the same position (repeatable; "
                 "default tcp://127.0.0.1:5556 for a single server)");
  app.add_option("--telemetry", telemetry,
                 "A bootstrap-agent --telemetry endpoint: what the agent perceives in the "
                 "watched worlds, drawn over their frames (repeatable)");
  app.add_option("--experiment", experiments,
                 "A bootstrap-agent experiment --out DIR: its learning curves, followed as the "
                 "directory grows (repeatable; a directory not there yet is waited for)");
  app.add_option("--listen", listen_text,
                 "HOST:PORT to serve the page on (port 0 = a free one, printed at start)")
      ->capture_default_str();
  app.add_flag("--insecure", insecure,
               "Allow a --listen address other than loopback without TLS and an access token "
               "(anyone who reaches it sees every world)");
  app.add_option("--tls-cert", tls_cert,
                 "PEM certificate (chain) to serve HTTPS and WSS with (with --tls-key)");
  app.add_option("--tls-key", tls_key, "PEM private key of --tls-cert");
  app.add_option("--token-file", token_file,
                 "File holding the access token every request must carry (16 or more of "
                 "A-Z a-z 0-9 . _ ~ -); the page is opened once as /?token=TOKEN");
  app.add_flag("--allow-control", allow_control,
               "Let the page create real-time worlds and play them with the keyboard (off: the "
               "page may only watch)");
  app.add_option("--viewer-queue", queue_frames,
                 "Frames queued per browser before the oldest is dropped")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.add_option("--ack-window", ack_window,
                 "Frames in flight per watched world to a page that acknowledges what it drew "
                 "(the page does); older waiting frames are dropped for newer ones (0 = no "
                 "window)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  app.add_option("--log-format", log_format, "Log lines as text or one JSON object per line")
      ->capture_default_str()
      ->check(CLI::IsMember({"text", "json"}));
  pong::client::CurveKeyFiles key_files;
  pong::client::AddCurveKeyFlags(app, key_files);
  CLI11_PARSE(app, argc, argv);
  (void)pong::web::UseLogFormat(log_format);  // the flag's check admits valid names only
  using pong::web::Log;
  using pong::web::LogLevel;

  if (servers.empty()) servers.emplace_back("tcp://127.0.0.1:5555");
  if (streams.empty() && servers.size() == 1) streams.emplace_back("tcp://127.0.0.1:5556");
  auto listen = pong::web::ParseListenAddress(listen_text);
  if (!listen.ok()) {
    Log(LogLevel::kError, listen.status().message());
    return 1;
  }
  std::string token;
  if (!token_file.empty()) {
    auto read = pong::web::ReadAccessToken(token_file);
    if (!read.ok()) {
      Log(LogLevel::kError, read.status().message());
      return 1;
    }
    token = *read;
  }
  const bool tls = !tls_cert.empty() || !tls_key.empty();
  if (!listen->loopback && !(tls && !token.empty())) {
    if (!insecure) {
      Log(LogLevel::kError,
          fmt::format("--listen {} is not a loopback address, so it needs TLS (--tls-cert and "
                      "--tls-key) and an access token (--token-file){}: without them anyone "
                      "who reaches it sees every world. Give both, or listen on 127.0.0.1 and "
                      "reach it through an SSH tunnel (docs/WEB.md), or pass --insecure",
                      listen_text,
                      tls ? " (TLS is given, the token is not)"
                          : (token.empty() ? "" : " (the token is given, TLS is not)")));
      return 1;
    }
    Log(LogLevel::kWarning,
        fmt::format("WARNING: serving {} on {} (--insecure): anyone who reaches it {}",
                    tls ? "HTTPS" : "plain HTTP", listen_text,
                    token.empty() ? "sees every world"
                                  : "and reads the token off the wire sees every world"));
  }
  pong::client::ClientOptions client_options{.client_name = "pong-web"};
  if (auto s = pong::client::LoadCurveKeys(key_files, client_options); !s.ok()) {
    Log(LogLevel::kError, s.message());
    return 1;
  }
  pong::web::GatewayOptions options;
  options.servers = servers;
  options.streams = streams;
  options.telemetry = telemetry;
  options.experiments = experiments;
  options.client = client_options;
  options.listen = *listen;
  options.viewer_queue_frames = queue_frames;
  options.ack_window_frames = ack_window;
  options.allow_control = allow_control;
  options.tls_cert_file = tls_cert;
  options.tls_key_file = tls_key;
  options.token = token;

  // SIGINT and SIGTERM are waited for here, blocked in every thread started after this.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  auto gateway = pong::web::Gateway::Start(std::move(options));
  if (!gateway.ok()) {
    Log(LogLevel::kError, gateway.status().message());
    return 1;
  }
  const std::string host =
      listen->host.find(':') == std::string::npos ? listen->host : "[" + listen->host + "]";
  Log(LogLevel::kInfo,
      fmt::format("serving {}://{}:{}/ ({} server{}{})", tls ? "https" : "http", host,
                  (*gateway)->port(), servers.size(), servers.size() == 1 ? "" : "s",
                  token.empty() ? "" : ", access token required"));
  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  Log(LogLevel::kInfo, "stopping");
  return 0;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  pong::web::Log(pong::web::LogLevel::kError, e.what());
  return 1;
}
