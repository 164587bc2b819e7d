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

// temp_directory_path() / "NAME_SUITE_TEST_PID.EXT" for `file` "NAME.EXT" (the extension, if
// any, kept last), with the running test's names (their '/' made '_', as value-parameterized
// tests have them); outside a test, "NAME_PID.EXT".
inline std::filesystem::path UniqueTempPath(std::string_view file) {
  const std::filesystem::path given(file);
  std::string name = given.stem().string();
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info()) {
    name.append("_").append(info->test_suite_name()).append("_").append(info->name());
  }
  name.append("_").append(std::to_string(::getpid())).append(given.extension().string());
  std::replace(name.begin(), name.end(), '/', '_');
  return std::filesystem::temp_directory_path() / name;
}

}  // namespace pong::testing
