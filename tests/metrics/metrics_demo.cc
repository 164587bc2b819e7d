// pong-metrics-demo: serves a registry of every metric kind on a free loopback port for
// test_metrics.py, which scrapes and parses it. Prints the URL, then, per line read on
// standard input, observes that many seconds in the histogram and counts one request, so the
// test can make the metrics move; exits at end of input.

#include <fmt/format.h>

#include <cstdio>
#include <iostream>
#include <string>

#include "metrics/metrics_server.h"
#include "metrics/registry.h"

int main() {
  pong::metrics::Registry registry;
  auto& requests = registry.AddCounter("pong_demo_requests_total", "Requests handled",
                                       {{"type", "step"}, {"code", "ok"}});
  registry.AddCounter("pong_demo_requests_total", "Requests handled",
                      {{"type", "reset"}, {"code", "not_found"}});
  auto& worlds = registry.AddGauge("pong_demo_worlds", "Worlds open\nnow, a \\ in help");
  worlds.Set(3);
  registry.AddGauge("pong_demo_label_escapes", "A label value with \" \\ and a line feed",
                    {{"value", "a\"b\\c\nd"}});
  auto& seconds =
      registry.AddHistogram("pong_demo_handling_seconds", "Handling time",
                            pong::metrics::ExponentialBuckets(0.001, 10, 4), {{"type", "step"}});
  auto server = pong::metrics::MetricsServer::Start(
      registry, {.address = "127.0.0.1:0", .timeout = std::chrono::milliseconds(1000)});
  if (!server.ok()) {
    fmt::print(stderr, "pong-metrics-demo: {}\n", server.status().message());
    return 1;
  }
  fmt::print("{}\n", (*server)->url());
  std::fflush(stdout);
  std::string line;
  while (std::getline(std::cin, line)) {
    seconds.Observe(std::stod(line));
    requests.Increment();
    fmt::print("ok\n");
    std::fflush(stdout);
  }
  return 0;
}
