#pragma once
#include <cstdint>

namespace hord {
// Peak resident set size of this process so far, kB (0 if unknown).
std::int64_t peak_rss_kb();
// Resident set size of this process now, kB (0 if unknown).
std::int64_t current_rss_kb();
}  // namespace hord
