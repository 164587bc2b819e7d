// A path under the system's temporary directory that no other test is using. ctest runs each
// test as a process of its own, several at a time, so a fixed file name would be shared by the
// tests of one fixture running side by side, each removing the others' files.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <string_view>

#include <gtest/gtest.h>

namespace pong::testing {

// temp_directory_path() / "STEM_SUITE_TEST_PID", with the running test's names (their '/' made
// '_', as value-parameterized tests have them).
inline std::filesystem::path UniqueTempPath(std::string_view stem) {
  std::string name(stem);
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info()) {
    name.append("_").append(info->test_suite_name()).append("_").append(info->name());
  }
  name.append("_").append(std::to_string(::getpid()));
  std::replace(name.begin(), name.end(), '/', '_');
  return std::filesystem::temp_directory_path() / name;
}

}  // namespace pong::testing
