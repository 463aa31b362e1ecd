#pragma once
#include <vector>

#include "hord/check.hpp"

namespace hord::detail {

// Lengths of the distinct edges of `cells` (tetrahedra or triangles) between
// `u` points (u-space: one unit is one voxel of the smallest spacing, the same
// in every direction); `voxel` is that voxel's world size and `world` the
// points in world coordinates (for the end points of the longest edge).
template <int D>
EdgeReport edge_lengths(const std::vector<Vec<D>>& u, const std::vector<Vec<D>>& world,
                        const std::vector<std::array<std::int32_t, D + 1>>& cells, double voxel);

}  // namespace hord::detail
