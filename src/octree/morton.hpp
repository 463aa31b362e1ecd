// Morton (Z-order) keys of lattice points: bits of the coordinates interleaved,
// axis 0 lowest. The children of a cell are contiguous and in key order, which
// is what makes a sorted array of leaf keys a complete octree (quadtree).
#pragma once
#include <array>
#include <cstdint>

namespace hord::octree {

inline constexpr int kMaxLevel3 = 20;  // 2^20 voxels per axis in 3D (60 bits)
inline constexpr int kMaxLevel2 = 30;  // 2^30 per axis in 2D

inline std::uint64_t spread3(std::uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}
inline std::uint64_t compact3(std::uint64_t x) {
  x &= 0x1249249249249249ULL;
  x = (x ^ (x >> 2)) & 0x10c30c30c30c30c3ULL;
  x = (x ^ (x >> 4)) & 0x100f00f00f00f00fULL;
  x = (x ^ (x >> 8)) & 0x1f0000ff0000ffULL;
  x = (x ^ (x >> 16)) & 0x1f00000000ffffULL;
  x = (x ^ (x >> 32)) & 0x1fffff;
  return x;
}
inline std::uint64_t spread2(std::uint64_t x) {
  x &= 0xffffffff;
  x = (x | x << 16) & 0x0000ffff0000ffffULL;
  x = (x | x << 8) & 0x00ff00ff00ff00ffULL;
  x = (x | x << 4) & 0x0f0f0f0f0f0f0f0fULL;
  x = (x | x << 2) & 0x3333333333333333ULL;
  x = (x | x << 1) & 0x5555555555555555ULL;
  return x;
}
inline std::uint64_t compact2(std::uint64_t x) {
  x &= 0x5555555555555555ULL;
  x = (x ^ (x >> 1)) & 0x3333333333333333ULL;
  x = (x ^ (x >> 2)) & 0x0f0f0f0f0f0f0f0fULL;
  x = (x ^ (x >> 4)) & 0x00ff00ff00ff00ffULL;
  x = (x ^ (x >> 8)) & 0x0000ffff0000ffffULL;
  x = (x ^ (x >> 16)) & 0xffffffffULL;
  return x;
}

template <int D>
inline std::uint64_t morton(const std::array<std::int32_t, D>& p) {
  if constexpr (D == 3)
    return spread3(static_cast<std::uint64_t>(p[0])) | spread3(static_cast<std::uint64_t>(p[1])) << 1 |
           spread3(static_cast<std::uint64_t>(p[2])) << 2;
  else
    return spread2(static_cast<std::uint64_t>(p[0])) | spread2(static_cast<std::uint64_t>(p[1])) << 1;
}

template <int D>
inline std::array<std::int32_t, D> demorton(std::uint64_t k) {
  if constexpr (D == 3)
    return {static_cast<std::int32_t>(compact3(k)), static_cast<std::int32_t>(compact3(k >> 1)),
            static_cast<std::int32_t>(compact3(k >> 2))};
  else
    return {static_cast<std::int32_t>(compact2(k)), static_cast<std::int32_t>(compact2(k >> 1))};
}

}  // namespace hord::octree
