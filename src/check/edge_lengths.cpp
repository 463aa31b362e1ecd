#include "check/edge_lengths.hpp"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace hord::detail {

template <int D>
EdgeReport edge_lengths(const std::vector<Vec<D>>& u, const std::vector<Vec<D>>& world,
                        const std::vector<std::array<std::int32_t, D + 1>>& cells, double voxel) {
  EdgeReport r;
  std::vector<std::uint64_t> keys;
  keys.reserve(cells.size() * (D == 3 ? 6 : 3));
  for (const auto& c : cells)
    for (int i = 0; i <= D; ++i)
      for (int j = i + 1; j <= D; ++j) {
        auto a = static_cast<std::uint32_t>(c[static_cast<std::size_t>(i)]);
        auto b = static_cast<std::uint32_t>(c[static_cast<std::size_t>(j)]);
        if (a == b) continue;
        if (a > b) std::swap(a, b);
        keys.push_back(static_cast<std::uint64_t>(a) << 32 | b);
      }
  tbb::parallel_sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  r.edges = static_cast<std::int64_t>(keys.size());
  if (keys.empty()) return r;
  double lo2 = INFINITY, hi2 = -1;
  std::uint64_t longest = keys[0];
  for (auto k : keys) {
    const auto& p = u[k >> 32];
    const auto& q = u[k & 0xffffffffu];
    double l2 = 0;
    for (int a = 0; a < D; ++a) l2 += (p[a] - q[a]) * (p[a] - q[a]);
    lo2 = std::min(lo2, l2);
    if (l2 > hi2) hi2 = l2, longest = k;
  }
  r.min_voxels = std::sqrt(lo2), r.max_voxels = std::sqrt(hi2);
  r.min_world = r.min_voxels * voxel, r.max_world = r.max_voxels * voxel;
  for (int a = 0; a < D; ++a) {
    r.longest_from[static_cast<std::size_t>(a)] = world[longest >> 32][a];
    r.longest_to[static_cast<std::size_t>(a)] = world[longest & 0xffffffffu][a];
  }
  return r;
}

template EdgeReport edge_lengths<2>(const std::vector<Vec<2>>&, const std::vector<Vec<2>>&,
                                    const std::vector<std::array<std::int32_t, 3>>&, double);
template EdgeReport edge_lengths<3>(const std::vector<Vec<3>>&, const std::vector<Vec<3>>&,
                                    const std::vector<std::array<std::int32_t, 4>>&, double);

}  // namespace hord::detail
