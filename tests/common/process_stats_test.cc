// ResidentBytes and OpenFds: what /proc says of a process, as the tools and the server tests
// read it. Checked on this test's own process, whose memory and descriptors it controls.
#include "common/process_stats.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <optional>
#include <vector>

namespace p2p {
namespace {

TEST(ResidentBytes, GrowsWhenMemoryIsTouched) {
  const std::optional<uint64_t> before = ResidentBytes(getpid());
  ASSERT_TRUE(before.has_value());
  EXPECT_GT(*before, 0u);
  constexpr size_t kBytes = 64 << 20;
  std::vector<uint8_t> block(kBytes, 1);  // written, so resident
  const std::optional<uint64_t> after = ResidentBytes(getpid());
  ASSERT_TRUE(after.has_value());
  EXPECT_GE(*after, *before + kBytes / 2) << "the 64 MB block does not show in VmRSS";
  EXPECT_EQ(block[kBytes - 1], 1);
}

TEST(OpenFds, CountsADescriptorWhileItIsOpen) {
  const std::optional<size_t> before = OpenFds(getpid());
  ASSERT_TRUE(before.has_value());
  const int fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  EXPECT_EQ(OpenFds(getpid()), *before + 1);
  close(fd);
  EXPECT_EQ(OpenFds(getpid()), *before);
}

TEST(ProcessStats, AProcessThatDoesNotExistHasNoFigures) {
  EXPECT_EQ(ResidentBytes(-1), std::nullopt);
  EXPECT_EQ(OpenFds(-1), std::nullopt);
}

}  // namespace
}  // namespace p2p
