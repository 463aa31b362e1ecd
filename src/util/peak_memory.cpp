#include "util/peak_memory.hpp"

#include <sys/resource.h>

namespace hord {
std::int64_t peak_rss_kb() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0;
  return u.ru_maxrss;  // kB on Linux
}
}  // namespace hord
