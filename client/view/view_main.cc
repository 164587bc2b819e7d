// pong-view: a spectator. Subscribes to one world's frame stream and shows it live (an OpenCV
// window where a display exists, text with --ascii), and/or records it with --record.
//
// A lock-step world only streams when someone steps it: pong-view watches, something else
// (an agent, or a real-time world created with tick_rate_hz) must drive the world.

#include <fmt/format.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "client/flags/curve_key_flags.h"
#include "client/flags/number_checks.h"
#include "client/view/ascii_frame.h"
#include "client/view/frame_image.h"
#include "client/view/frame_recorder.h"
#include "metrics/json_log.h"
#include "pong/client/client.h"
#include "pong/client/frame_decoding.h"
#include "pong/client/stream_subscriber.h"

namespace {

using pong::metrics::LineLevel;

// pong-view's own lines, all on stderr (stdout carries the text frames): "pong-view: ..." as
// text, or one JSON record each with --log-format json.
void Log(LineLevel level, const std::string& message) {
  pong::metrics::LogLine(level, "pong-view", message, pong::metrics::NoteStream::kStderr);
}

std::atomic<bool> g_stop{false};

extern "C" void OnSignal(int /*signal*/) { g_stop.store(true); }

const char* ActionName(pong::v1::Action action) {
  switch (action) {
    case pong::v1::ACTION_UP:
      return "UP";
    case pong::v1::ACTION_DOWN:
      return "DOWN";
    case pong::v1::ACTION_STEADY:
      return "STEADY";
    default:
      return "-";
  }
}

// The world to watch: `requested`, or the lowest id the server lists.
// Every client's worlds are listed (ListWorlds.all_clients): a spectator watches worlds other
// clients created. A CURVE server allows that to its --operator-keys only; others pass --world.
std::optional<uint64_t> PickWorld(const std::string& server, std::optional<uint64_t> requested,
                                  const pong::client::ClientOptions& options) {
  if (requested) return requested;
  auto client = pong::client::Client::Connect(server, options);
  if (!client.ok()) {
    Log(LineLevel::kError, client.status().message());
    return std::nullopt;
  }
  auto list = client->ListWorlds(/*all_clients=*/true);
  if (!list.ok()) {
    Log(LineLevel::kError, list.status().message() + "; pass --world ID to watch a world you know");
    return std::nullopt;
  }
  if (list->worlds().empty()) {
    Log(LineLevel::kError,
        fmt::format("no world is open on {}; create one or pass --world", server));
    return std::nullopt;
  }
  uint64_t id = list->worlds(0).world_id();
  for (const auto& w : list->worlds()) id = std::min(id, w.world_id());
  if (list->worlds_size() > 1) {
    Log(LineLevel::kNote,
        fmt::format("{} worlds open, watching world {} (pass --world)", list->worlds_size(), id));
  }
  return id;
}

// Whether a window can open. Checked before touching highgui: its Qt backend aborts the
// process when the display named in DISPLAY cannot be reached. A local X display (":N",
// "unix:N") needs its socket /tmp/.X11-unix/XN; a Wayland one its socket in XDG_RUNTIME_DIR;
// a remote X display ("host:N", e.g. ssh forwarding) is assumed reachable. A Qt platform
// chosen explicitly that needs no display server (QT_QPA_PLATFORM=offscreen, vnc, ...) counts.
bool HasDisplay() {
  const char* qpa = std::getenv("QT_QPA_PLATFORM");
  if (qpa != nullptr && *qpa != '\0' && !std::string_view(qpa).starts_with("xcb") &&
      !std::string_view(qpa).starts_with("wayland")) {
    return true;
  }
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  const char* runtime = std::getenv("XDG_RUNTIME_DIR");
  if (wayland != nullptr && *wayland != '\0' && runtime != nullptr &&
      std::filesystem::exists(std::filesystem::path(runtime) / wayland)) {
    return true;
  }
  const char* x11 = std::getenv("DISPLAY");
  if (x11 == nullptr || *x11 == '\0') return false;
  std::string display = x11;
  if (display.starts_with("unix:")) display = display.substr(4);
  if (!display.starts_with(":")) return true;
  const std::string number = display.substr(1, display.find('.') - 1);
  return std::filesystem::exists("/tmp/.X11-unix/X" + number);
}

}  // namespace

int main(int argc, char** argv) try {
  std::string server = "tcp://127.0.0.1:5555";
  std::string stream = "tcp://127.0.0.1:5556";
  std::optional<uint64_t> world;
  bool ascii = false;
  std::string cell_text = "4x8";
  std::string record;
  int max_frames = 0;
  double fps = 30;
  int scale = 2;
  int idle_timeout_ms = 0;

  CLI::App app{"pong-view: watch (and record) a Pong world's frame stream"};
  pong::client::ReadableFlagErrors(app);
  app.add_option("--server", server, "Request endpoint, used to list the worlds")
      ->capture_default_str();
  app.add_option("--stream", stream, "Frame stream endpoint")->capture_default_str();
  app.add_option("--world", world, "World id to watch (default: the first open world)");
  app.add_flag("--ascii", ascii, "Draw frames as text in the terminal ('#' on, '.' off)");
  app.add_option("--ascii-cell", cell_text, "Pixels per character, WxH (1x1 = exact)")
      ->capture_default_str();
  app.add_option("--record", record,
                 "Record to PATH: *.avi = MJPEG video, otherwise a folder of PNG frames. "
                 "Recording stops when the episode ends or after --frames frames")
      ->capture_default_str();
  app.add_option("--frames", max_frames, "Stop after this many frames (0 = no limit)")
      ->check(pong::client::WholeAtLeast(0));
  app.add_option("--fps", fps, "Frame rate of a recorded video")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
  app.add_option("--scale", scale, "Window magnification")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  app.add_option("--idle-timeout-ms", idle_timeout_ms,
                 "Exit with status 2 when no frame arrives for this long (0 = wait forever)")
      ->check(pong::client::WholeAtLeast(0));
  std::string log_format = "text";
  app.add_option("--log-format", log_format,
                 "Its own lines on stderr as text or as one JSON object per line (for log "
                 "collectors)")
      ->capture_default_str()
      ->check(CLI::IsMember({"text", "json"}));
  pong::client::CurveKeyFiles key_files;
  pong::client::AddCurveKeyFlags(app, key_files);
  CLI11_PARSE(app, argc, argv);
  if (log_format == "json") pong::metrics::LogToStderr("pong-view");
  (void)pong::metrics::SetLogFormat(log_format);  // the flag's check admits valid names only
  pong::client::ClientOptions client_options{.client_name = "pong-view"};
  if (auto s = pong::client::LoadCurveKeys(key_files, client_options); !s.ok()) {
    Log(LineLevel::kError, s.message());
    return 1;
  }

  pong::view::AsciiCell cell;
  if (std::sscanf(cell_text.c_str(), "%dx%d", &cell.width, &cell.height) != 2 || cell.width < 1 ||
      cell.height < 1) {
    Log(LineLevel::kError, "--ascii-cell wants WxH, e.g. 4x8; got " + cell_text);
    return 1;
  }
  const auto world_id = PickWorld(server, world, client_options);
  if (!world_id) return 1;
  auto subscriber = pong::client::StreamSubscriber::Connect(stream, *world_id, client_options);
  if (!subscriber.ok()) {
    Log(LineLevel::kError, subscriber.status().message());
    return 1;
  }

  // Live view: the window where a display exists, unless text was asked for. Without a
  // display, text is the fallback unless the run only records.
  bool window = !ascii && HasDisplay();
  const char* kWindow = "pong-view";
  if (window) {
    try {
      cv::namedWindow(kWindow, cv::WINDOW_AUTOSIZE);
    } catch (const cv::Exception& e) {
      Log(LineLevel::kWarning, fmt::format("no window ({}); drawing text instead", e.what()));
      window = false;
    }
  }
  const bool text = ascii || (!window && record.empty());
  const bool clear_screen = text && isatty(STDOUT_FILENO);

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  Log(LineLevel::kNote,
      fmt::format("watching world {} (topic world/{}/) at {}", *world_id, *world_id, stream));

  std::optional<pong::view::FrameRecorder> recorder;
  p2p::BitFrame frame;
  std::string ascii_text;
  cv::Mat image;
  cv::Mat shown;
  int frames = 0;
  uint32_t episode = 0;
  uint32_t first_step = 0;
  uint32_t last_step = 0;
  int status = 0;
  auto last_frame = std::chrono::steady_clock::now();
  while (!g_stop.load()) {
    auto message = subscriber->Next(100);
    if (!message) {
      if (idle_timeout_ms > 0 && std::chrono::steady_clock::now() - last_frame >
                                     std::chrono::milliseconds(idle_timeout_ms)) {
        Log(LineLevel::kError,
            fmt::format("no frame from world {} for {} ms", *world_id, idle_timeout_ms));
        status = 2;
        break;
      }
      if (window) cv::waitKey(1);
      continue;
    }
    last_frame = std::chrono::steady_clock::now();
    const auto& obs = message->observation();
    if (auto s = pong::client::DecodeFrame(obs.frame(), frame); !s.ok()) {
      Log(LineLevel::kError, s.message());
      status = 1;
      break;
    }
    if (frames == 0) {
      episode = obs.episode();
      first_step = obs.step();
    }
    last_step = obs.step();
    ++frames;
    if (text) {
      pong::view::RenderAscii(frame, cell, ascii_text);
      fmt::print("{}world {} episode {} step {} reward {} action {}\n{}",
                 clear_screen ? "\x1b[H\x1b[J" : "", obs.world_id(), obs.episode(), obs.step(),
                 obs.reward(), ActionName(message->action()), ascii_text);
      std::fflush(stdout);
    }
    if (window) {
      pong::view::ToMat(frame, 255, image);
      cv::resize(image, shown, {}, scale, scale, cv::INTER_NEAREST);
      cv::imshow(kWindow, shown);
      const int key = cv::waitKey(1);
      if (key == 'q' || key == 27) break;
    }
    if (!record.empty()) {
      if (!recorder) {
        auto opened = pong::view::FrameRecorder::Open(record, frame.width(), frame.height(), fps);
        if (!opened.ok()) {
          Log(LineLevel::kError, opened.status().message());
          status = 1;
          break;
        }
        recorder.emplace(std::move(*opened));
      }
      if (auto s = recorder->Add(frame); !s.ok()) {
        Log(LineLevel::kError, s.message());
        status = 1;
        break;
      }
      if (obs.terminated() || obs.truncated()) break;
    }
    if (max_frames > 0 && frames >= max_frames) break;
  }
  if (recorder) {
    recorder->Close();
    Log(LineLevel::kNote, fmt::format("recorded {} frames (episode {}, steps {}..{}) to {}",
                                      recorder->frames(), episode, first_step, last_step, record));
  }
  return status;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  Log(LineLevel::kError, e.what());
  return 1;
}
