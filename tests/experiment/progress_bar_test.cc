// The progress bar on a terminal (a pseudo-terminal, so no tty is needed): a line printed
// from elsewhere in the process while the bar is drawn goes above the bar, not into it.

#include "agent/experiment/progress_bar.h"

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include <gtest/gtest.h>

namespace bootstrap::experiment {
namespace {

// A pseudo-terminal in raw mode (no "\n" to "\r\n"): `out` writes to it as to a terminal,
// Read() returns what was written once `out` is closed.
class PseudoTerminal {
 public:
  PseudoTerminal() {
    int terminal = -1;
    if (openpty(&controller_, &terminal, nullptr, nullptr, nullptr) != 0) return;
    termios raw{};
    tcgetattr(terminal, &raw);
    cfmakeraw(&raw);
    tcsetattr(terminal, TCSANOW, &raw);
    out = fdopen(terminal, "w");
  }
  ~PseudoTerminal() {
    if (out != nullptr) std::fclose(out);
    if (controller_ >= 0) close(controller_);
  }
  std::string Read() {
    std::fclose(out);
    out = nullptr;
    std::string text;
    char buffer[4096];
    for (ssize_t n = 0; (n = read(controller_, buffer, sizeof buffer)) > 0;) text.append(buffer, n);
    return text;
  }

  std::FILE* out = nullptr;

 private:
  int controller_ = -1;
};

TEST(ProgressBar, ALinePrintedWhileTheBarIsDrawnGoesAboveItAndTheBarIsRedrawn) {
  PseudoTerminal terminal;
  ASSERT_NE(terminal.out, nullptr);
  {
    ProgressBar bar(8, 0, terminal.out);
    bar.TrialDone();
    PrintLine(terminal.out, "waiting up to 300 s for a server: tcp://127.0.0.1:1");
    bar.Finish();
    PrintLine(terminal.out, "after the bar");
  }
  const std::string text = terminal.Read();
  const std::string bar = "\r[##------------------] 1/8 trials";
  // The line clears the bar's row first and ends its own; the bar comes back below it.
  EXPECT_NE(text.find("\rwaiting up to 300 s for a server: tcp://127.0.0.1:1\033[K\n" + bar),
            std::string::npos)
      << text;
  // After Finish the bar is off the terminal: a line is printed as it is, the bar not redrawn.
  const size_t after = text.find("after the bar");
  ASSERT_NE(after, std::string::npos) << text;
  EXPECT_EQ(text.substr(after - 1), "\nafter the bar\n") << text;
}

TEST(ProgressBar, WithNoBarOnTheStreamALineIsPrintedAsItIs) {
  PseudoTerminal terminal;
  ASSERT_NE(terminal.out, nullptr);
  const ProgressBar silent(8, 0, nullptr);
  PrintLine(terminal.out, "server lost: trial 3 of agent 'full' on tcp://127.0.0.1:1");
  EXPECT_EQ(terminal.Read(), "server lost: trial 3 of agent 'full' on tcp://127.0.0.1:1\n");
}

}  // namespace
}  // namespace bootstrap::experiment
