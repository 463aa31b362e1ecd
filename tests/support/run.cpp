#include "run.hpp"

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "paths.hpp"

namespace hord::test {

RunResult run(const std::string& program, const std::string& args) {
  static int counter = 0;
  const std::string base = tmp_path("run" + std::to_string(counter++));
  const std::string cmd = program + " " + args + " >" + base + ".out 2>" + base + ".err";
  RunResult r;
  const int st = std::system(cmd.c_str());
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  auto slurp = [](const std::string& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  return r;
}

}  // namespace hord::test
