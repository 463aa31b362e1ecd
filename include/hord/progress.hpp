// Progress on a terminal: "stage  42%" rewritten in place on stderr. Silent
// when stderr is not a TTY or when disabled (--quiet).
#pragma once
#include <chrono>
#include <mutex>
#include <string>

namespace hord {

class Progress {
 public:
  explicit Progress(bool enabled);
  ~Progress();
  // fraction in [0, 1]; cheap to call often (redraws at most ~10 times a second).
  void update(const std::string& stage, double fraction);
  void finish();  // clears the line
  bool enabled() const { return enabled_; }

 private:
  bool enabled_;
  std::mutex mutex_;
  std::string stage_;
  int percent_ = -1;
  std::chrono::steady_clock::time_point last_{};
  bool drawn_ = false;
};

}  // namespace hord
