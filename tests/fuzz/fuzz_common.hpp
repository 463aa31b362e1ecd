// Shared pieces of the fuzz harnesses (tests/fuzz/fuzz_*.cpp).
//
// Each harness defines LLVMFuzzerTestOneInput. It is linked either with
// libFuzzer (clang, -DHORD_FUZZ=ON: new fuzzing) or with replay_main.cpp
// (any compiler, under ASan+UBSan: the stored corpora and regression inputs,
// as a CTest test). A harness aborts (require) when a property fails: a
// reader that returns a malformed error, a mesh that breaks a guarantee;
// a crash, an uncaught exception, a sanitizer report, a hang or an
// allocation beyond libFuzzer's limits are findings by themselves.
#pragma once
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>

namespace hord::fuzz {

[[noreturn]] inline void die(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz property failed: %s: %s\n", what, detail.c_str());
  std::fflush(stderr);
  std::abort();
}

inline void require(bool ok, const char* what, const std::string& detail = {}) {
  if (!ok) die(what, detail);
}

// Errors are one line starting with the path (the project's convention).
inline void require_error_names_file(const std::string& error, const std::string& path) {
  require(error.rfind(path + ": ", 0) == 0, "error does not start with the path", error);
  require(error.find('\n') == std::string::npos && error.find('\r') == std::string::npos, "error is not one line",
          error);
}

// A private scratch folder per process (tmpfs when there is one), so that
// parallel fuzzers and the replay test do not share files.
inline char g_scratch_for_exit[4096];  // removed at exit (after static strings are gone)

inline const std::string& scratch_dir() {
  static const std::string dir = [] {
    const char* base = std::getenv("HORD_FUZZ_TMP");
    const std::string b = base && *base ? base : (access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp");
    const std::string d = b + "/hord-fuzz-" + std::to_string(getpid());
    std::error_code ec;
    std::filesystem::create_directories(d, ec);
    if (ec || d.size() >= sizeof g_scratch_for_exit) die("cannot create scratch folder", d);
    std::memcpy(g_scratch_for_exit, d.c_str(), d.size() + 1);
    std::atexit([] {
      std::error_code e;
      std::filesystem::remove_all(std::filesystem::path(g_scratch_for_exit), e);
    });
    return d;
  }();
  return dir;
}

// Writes `data` to SCRATCH/name and returns the path.
inline std::string write_scratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string path = scratch_dir() + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) die("cannot write scratch file", path);
  if (size && std::fwrite(data, 1, size, f) != size) die("cannot write scratch file", path);
  std::fclose(f);
  return path;
}

// Little reader over the fuzz input: bytes run out into zeros.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}
  std::uint8_t byte() { return i_ < n_ ? p_[i_++] : 0; }
  std::uint16_t u16() {
    const std::uint16_t lo = byte();
    return static_cast<std::uint16_t>(lo | (byte() << 8));
  }
  std::size_t left() const { return n_ - i_; }
  const std::uint8_t* rest() const { return p_ + i_; }
  void skip(std::size_t k) { i_ += k < left() ? k : left(); }

 private:
  const std::uint8_t* p_;
  std::size_t n_, i_ = 0;
};

}  // namespace hord::fuzz
