#include "hord/atomic_file.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>

namespace hord {

namespace {

// Temporaries being written, for the signal handler: a fixed table of paths,
// each published by an atomic state (lock-free, so safe to read in a handler).
// A slot is claimed (kWriting) while its path is copied in, then kLive.
constexpr int kSlots = 32;
constexpr std::size_t kPathBytes = 4096;
enum SlotState : int { kFree = 0, kWriting = 1, kLive = 2 };
struct TempSlot {
  std::atomic<int> state{kFree};
  char path[kPathBytes];
};
TempSlot g_temps[kSlots];
static_assert(std::atomic<int>::is_always_lock_free);

// Registers `path` until destroyed (a path that does not fit is not covered).
class TempRegistration {
 public:
  explicit TempRegistration(const std::string& path) {
    if (path.size() >= kPathBytes) return;
    for (int i = 0; i < kSlots; ++i) {
      int expected = kFree;
      if (g_temps[i].state.compare_exchange_strong(expected, kWriting, std::memory_order_acquire)) {
        std::memcpy(g_temps[i].path, path.c_str(), path.size() + 1);
        g_temps[i].state.store(kLive, std::memory_order_release);
        slot_ = i;
        return;
      }
    }
  }
  ~TempRegistration() {
    if (slot_ >= 0) g_temps[slot_].state.store(kFree, std::memory_order_release);
  }
  TempRegistration(const TempRegistration&) = delete;
  TempRegistration& operator=(const TempRegistration&) = delete;

 private:
  int slot_ = -1;
};

extern "C" void remove_temporaries_and_die(int sig) {
  for (auto& t : g_temps)
    if (t.state.load(std::memory_order_acquire) == kLive) ::unlink(t.path);
  // Die of the same signal, as without the handler.
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  ::sigaction(sig, &dfl, nullptr);
  ::raise(sig);
}

std::string temp_name(const std::string& path, const std::string& temp_suffix) {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  char buf[32];
  std::snprintf(buf, sizeof buf, ".tmp-%08llx", static_cast<unsigned long long>(rng() & 0xffffffffu));
  if (temp_suffix.empty()) return path + buf;
  // Hidden, next to the target, and ending in exactly `temp_suffix`.
  const auto slash = path.find_last_of('/');
  const std::size_t name_at = slash == std::string::npos ? 0 : slash + 1;
  std::string stem = path.substr(name_at);
  if (stem.size() >= temp_suffix.size() &&
      std::equal(temp_suffix.begin(), temp_suffix.end(), stem.end() - static_cast<std::ptrdiff_t>(temp_suffix.size()),
                 [](char a, char b) {
                   return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
                 }))
    stem.resize(stem.size() - temp_suffix.size());
  return path.substr(0, name_at) + "." + stem + buf + temp_suffix;
}
}  // namespace

Result<void> write_atomically(const std::string& path,
                              const std::function<Result<void>(const std::string&)>& write,
                              const std::string& temp_suffix) {
  const std::string tmp = temp_name(path, temp_suffix);
  const TempRegistration registered(tmp);  // before the file exists, until it is renamed or removed
  Result<void> r = catch_failure(path, [&] { return write(tmp); });
  if (!r) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    return r;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    return Error{path + ": cannot create file: " + why};
  }
  return {};
}

void remove_temporaries_on_signal() {
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) != 0 || old.sa_handler == SIG_IGN) continue;
    struct sigaction sa {};
    sa.sa_handler = remove_temporaries_and_die;
    sigemptyset(&sa.sa_mask);
    // Block the other two while cleaning up, so one handler runs at a time.
    for (const int other : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&sa.sa_mask, other);
    ::sigaction(sig, &sa, nullptr);
  }
}

OutFile::OutFile(const std::string& path) : path_(path) {
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw Failure(std::string("cannot open for writing: ") + std::strerror(errno));
}

OutFile::~OutFile() {
  if (f_) std::fclose(f_);
}

void OutFile::write(const void* data, std::size_t bytes) {
  if (bytes && std::fwrite(data, 1, bytes, f_) != bytes)
    throw Failure(std::string("write failed: ") + std::strerror(errno));
}

void OutFile::close() {
  if (!f_) return;
  const bool bad = std::fflush(f_) != 0 || std::ferror(f_);
  const int err = errno;
  std::fclose(f_);
  f_ = nullptr;
  if (bad) throw Failure(std::string("write failed: ") + std::strerror(err));
}

}  // namespace hord
