// Locations of real data, the CLI and a scratch folder, fixed at configure time.
#pragma once
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace hord::test {

inline const std::string kAal = HORD_AAL_PATH;
inline const std::string kLiver = HORD_LIVER_PATH;
inline const std::string kCli = HORD_CLI_PATH;
inline const std::string kTestTool = HORD_TESTTOOL_PATH;

// A fresh scratch file path for this test.
inline std::string tmp_path(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string dir = std::string(HORD_TEST_TMP) + "/" + info->test_suite_name() + "." + info->name();
  std::filesystem::create_directories(dir);
  return dir + "/" + name;
}

// Real data: skip when missing, unless HORD_REQUIRE_REAL_DATA=1 (CI), then fail.
#define HORD_REQUIRE_FILE(path)                                                   \
  do {                                                                            \
    if (!std::filesystem::exists(path)) {                                         \
      const char* req = std::getenv("HORD_REQUIRE_REAL_DATA");                    \
      if (req && std::string(req) == "1") FAIL() << "missing real data " << path; \
      GTEST_SKIP() << "missing real data " << path;                               \
    }                                                                             \
  } while (0)

}  // namespace hord::test
