// The regions of a label image as unions of closed voxel cubes (squares in
// 2D): per material, its voxel count and the Euler characteristic of each
// connected component (closed cells touching anywhere, even at a corner, are
// connected).
//
// Computed on runs: maximal segments of one label along axis 0 of a voxel
// row. Components are a union-find over runs (a 512³ image has far fewer runs
// than voxels), and χ sums, along each row of lattice points, the lattice
// cells' contributions per stretch where the runs around do not change.
#pragma once
#include <cstdint>
#include <vector>

#include "hord/image.hpp"
#include "hord/topology.hpp"

namespace hord::detail {

// `labels` in the grid's linear order (axis 0 fastest), `dims` voxels per
// axis. Returns the materials (labels other than `background` that occur),
// in label order, with `cells` and `region` set; components numbered in the
// order of their first voxel, each material's χ list sorted.
template <int D>
std::vector<MaterialTopology> region_invariants(const std::vector<Label>& labels, const IVec<D>& dims, Label background);

}  // namespace hord::detail
