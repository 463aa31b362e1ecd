// SIGINT / SIGTERM leave no partial output and no temporary file
// (remove_temporaries_on_signal in src/io/atomic_file.cpp).
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "hord/atomic_file.hpp"
#include "support/paths.hpp"
#include "support/run.hpp"

namespace fs = std::filesystem;

namespace {

std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename().string());
  return v;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + " ";
  return s;
}

// Forks; the child writes `path` atomically and gets `sig` in the middle of
// the write. Returns the child's wait status.
int interrupted_write(const std::string& path, int sig) {
  const pid_t pid = fork();
  if (pid == 0) {
    hord::remove_temporaries_on_signal();
    auto r = hord::write_atomically(path, [&](const std::string& tmp) -> hord::Result<void> {
      hord::OutFile f(tmp);
      f.print("half of a mesh");
      f.close();
      if (!fs::exists(tmp)) _exit(10);  // the temporary must exist before the signal
      ::kill(getpid(), sig);
      _exit(11);  // not reached: the signal kills the process
    });
    _exit(r.ok() ? 12 : 13);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

}  // namespace

TEST(Interrupt, SignalDuringWriteRemovesTheTemporary) {
  for (const int sig : {SIGINT, SIGTERM}) {
    const std::string dir = hord::test::tmp_path("sig" + std::to_string(sig));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const int status = interrupted_write(dir + "/out.vtu", sig);
    ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    EXPECT_EQ(WTERMSIG(status), sig);
    EXPECT_TRUE(fs::is_empty(dir)) << joined(files_in(dir));
  }
}

TEST(Interrupt, WithoutTheHandlerTheTemporaryStays) {
  // The control: the same interrupted write leaves its temporary behind when
  // nobody cleans up, so the test above does test the handler.
  const std::string dir = hord::test::tmp_path("nohandler");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const pid_t pid = fork();
  if (pid == 0) {
    (void)hord::write_atomically(dir + "/out.vtu", [&](const std::string& tmp) -> hord::Result<void> {
      hord::OutFile f(tmp);
      f.print("x");
      f.close();
      ::kill(getpid(), SIGTERM);
      _exit(11);
    });
    _exit(12);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const auto left = files_in(dir);
  ASSERT_EQ(left.size(), 1u) << joined(left);
  EXPECT_NE(left[0].find("out.vtu.tmp-"), std::string::npos) << left[0];
}

// `hord mesh` killed while it works: no output, no temporary, non-zero exit.
// The signal is sent as soon as the temporary output file appears (the write
// itself) when that can be seen, else after a fixed delay (during meshing).
TEST(Interrupt, HordMeshLeavesNothingBehind) {
  const std::string dir = hord::test::tmp_path("mesh");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string img = dir + "/img.nii.gz";
  auto r = hord::test::run(hord::test::kCli, "phantom voronoi --size 40 -o " + img);
  ASSERT_EQ(r.code, 0) << r.err;
  // While meshing: the full pipeline (decimation and verification take many
  // seconds), killed after 0.5 s. During the write: a fast undecimated run
  // with a large ASCII output, killed as soon as its temporary appears.
  const std::pair<int, bool> cases[] = {{SIGINT, false}, {SIGTERM, true}, {SIGINT, true}};
  for (const auto& [sig, during_write] : cases) {
    {
      const std::string out = dir + "/out.msh";
      const pid_t pid = fork();
      if (pid == 0) {
        const int devnull = ::open("/dev/null", O_WRONLY);
        ::dup2(devnull, 1);
        ::dup2(devnull, 2);
        if (during_write)  // a big ASCII output of the undecimated mesh makes the write last
          ::execl(hord::test::kCli.c_str(), "hord", "mesh", img.c_str(), "-o", out.c_str(), "-q", "--no-decimate",
                  "--no-verify", static_cast<char*>(nullptr));
        else
          ::execl(hord::test::kCli.c_str(), "hord", "mesh", img.c_str(), "-o", out.c_str(), "-q",
                  static_cast<char*>(nullptr));
        _exit(127);
      }
      bool saw_temp = false;
      const auto t0 = std::chrono::steady_clock::now();
      int status = 0;
      bool finished_first = false;
      for (;;) {
        if (waitpid(pid, &status, WNOHANG) == pid) {  // finished before we could signal it
          finished_first = true;
          break;
        }
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        bool temp = false;
        for (const auto& f : files_in(dir)) temp = temp || f.find(".tmp-") != std::string::npos;
        if ((during_write && temp) || (!during_write && s > 0.5) || s > 120) {
          saw_temp = temp;
          ::kill(pid, sig);
          waitpid(pid, &status, 0);
          break;
        }
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      const auto left = files_in(dir);
      if (finished_first) {
        fs::remove(out);
        ADD_FAILURE() << "hord mesh finished before it could be interrupted ("
                      << (during_write ? "its write was too quick to be seen" : "meshing took under 0.5 s")
                      << "); make the input larger";
        continue;
      }
      if (during_write && !saw_temp) {
        // The write was too quick to be caught: nothing to assert about it.
        fs::remove(out);
        ADD_FAILURE() << "the temporary output never appeared; make the input larger";
        continue;
      }
      EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig)
          << "signal " << sig << (during_write ? " during the write" : " during meshing") << ": status " << status;
      EXPECT_EQ(left.size(), 1u) << joined(left);  // only the input image
      EXPECT_FALSE(fs::exists(out));
    }
  }
}
