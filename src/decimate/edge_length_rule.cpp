#include "decimate/edge_length_rule.hpp"

#include <cmath>

namespace hord::decimate {

EdgeLengthRule EdgeLengthRule::at_most(std::optional<double> voxels) {
  EdgeLengthRule r;
  if (!voxels) return r;
  // |p - q|_u <= S  <=>  |p - q|^2 <= 4 S^2 in half-voxel units, an integer.
  const long double lim = 4.0L * static_cast<long double>(*voxels) * static_cast<long double>(*voxels);
  r.max_len2 = lim >= 4e18L ? std::numeric_limits<std::int64_t>::max() - 1 : static_cast<std::int64_t>(std::floor(lim));
  return r;
}

bool new_edges_ok(const State& s, const Star& a, std::int32_t b, const EdgeLengthRule& r) {
  if (!r.active()) return true;
  const L3& pb = s.pts[static_cast<std::size_t>(b)];
  for (auto t : a.tets) {
    if (s.has(t, b)) continue;
    for (auto y : s.tets[static_cast<std::size_t>(t)])
      if (y != a.v && !r.ok(pb, s.pts[static_cast<std::size_t>(y)])) return false;
  }
  return true;
}

}  // namespace hord::decimate
