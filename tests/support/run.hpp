// Running the hord CLI from tests.
#pragma once
#include <string>

namespace hord::test {

struct RunResult {
  int code = -1;        // exit status
  std::string out, err;
};

// Runs `program args...` through /bin/sh, capturing stdout and stderr.
RunResult run(const std::string& program, const std::string& args);

}  // namespace hord::test
