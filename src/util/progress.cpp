#include "hord/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace hord {

Progress::Progress(bool enabled) : enabled_(enabled && isatty(STDERR_FILENO)) {}

Progress::~Progress() { finish(); }

void Progress::update(const std::string& stage, double fraction) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const int pct = static_cast<int>(fraction * 100.0 + 0.5);
  const auto now = std::chrono::steady_clock::now();
  if (stage == stage_ && pct == percent_) return;
  if (stage == stage_ && now - last_ < std::chrono::milliseconds(100) && pct < 100) return;
  stage_ = stage;
  percent_ = pct;
  last_ = now;
  std::fprintf(stderr, "\r\033[K%-14s %3d%%", stage.c_str(), pct);
  std::fflush(stderr);
  drawn_ = true;
}

void Progress::finish() {
  if (!enabled_ || !drawn_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  std::fprintf(stderr, "\r\033[K");
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace hord
