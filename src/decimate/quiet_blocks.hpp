// Which blocks of a decimation sweep can be passed over: those where nothing
// changed since their vertices last had their edges tried.
//
// The driver (decimate.cpp) pushes an edge (v, x) of a block's vertex v only
// when the star of an end changed after an end in the block's cube was last
// tried, and marks v deferred (to be tried in full next sweep) when x lies
// outside the block's region. So a block pushes, tries and defers nothing when
// (a) every live vertex within reach of its cube last changed no later than
// every vertex of the cube was last tried, and (b) no edge at a vertex of the
// cube is longer (L∞) than the region's margin. Its visit would only set the
// vertices' "tried" stamps to the phase's start; passing over it leaves older
// ones, which every later comparison answers the same way: changes after this
// phase carry later stamps, and the changes before it that the stamps are
// compared with are the ones (a) bounds. The same mesh either way (tested).
// The summaries are taken when a shift's blocks are bucketed; a block that
// collapses edges in a phase changes stars anywhere in its region, so the
// driver marks the 27 buckets around it changed for the shift's later phases
// (without that, blocks beside it were passed over wrongly: tested).
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

namespace hord::decimate {

// Per bucket (a block's cube) of a sweep: summaries of its live vertices.
struct BucketSummary {
  std::uint64_t changed = 0;             // the latest change of a star
  std::uint64_t tried = ~std::uint64_t(0);  // the earliest "edges tried" stamp
  std::int32_t reach = 0;                // an upper bound on the longest edge (L∞, half voxels)
  void add(std::uint64_t c, std::uint64_t t, std::int32_t r) {
    changed = std::max(changed, c);
    tried = std::min(tried, t);
    reach = std::max(reach, r);
  }
};

// Block (bx, by, bz) of an n×n×n grid of buckets, whose region is its cube
// grown by `margin` (at most half the cube's side, so that the region lies in
// the 27 buckets around it). True if its visit would push no edge and defer no
// vertex: conditions (a) and (b) above.
inline bool block_is_quiet(const std::vector<BucketSummary>& sm, std::int32_t n, std::int32_t bx, std::int32_t by, std::int32_t bz,
                           std::int32_t margin) {
  auto at = [&](std::int32_t x, std::int32_t y, std::int32_t z) -> const BucketSummary& {
    return sm[static_cast<std::size_t>(x) + static_cast<std::size_t>(n) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(n) * static_cast<std::size_t>(z))];
  };
  const BucketSummary& me = at(bx, by, bz);
  if (me.reach > margin) return false;
  for (std::int32_t z = std::max(0, bz - 1); z <= std::min(n - 1, bz + 1); ++z)
    for (std::int32_t y = std::max(0, by - 1); y <= std::min(n - 1, by + 1); ++y)
      for (std::int32_t x = std::max(0, bx - 1); x <= std::min(n - 1, bx + 1); ++x)
        if (at(x, y, z).changed > me.tried) return false;
  return true;
}

}  // namespace hord::decimate
