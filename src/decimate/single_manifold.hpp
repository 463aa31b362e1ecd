// The paper's single manifold condition for a collapse a -> b (HORD §3.3,
// topology rule 2): every boundary vertex keeps the cumulative list of octree
// leaves it belongs to; a collapse of a boundary vertex is allowed only if the
// image's stratum inside the closed union of a's and b's leaves is one disk
// (two materials: their voxel faces) or one arc (three materials: the voxel
// edges where all three meet). b then belongs to the union.
#pragma once
#include <cstdint>
#include <vector>

#include "decimate/mesh_state.hpp"
#include "octree/linear_tree.hpp"
#include "octree/rooted_grid.hpp"

namespace hord::decimate {

class LeafMemberships {
 public:
  // The leaves whose closed cube holds each vertex.
  void setup(const State& s, const octree::LinearTree<3>& tree);
  // a's and b's leaves, sorted and unique, into `out`.
  void union_of(std::int32_t a, std::int32_t b, std::vector<std::int32_t>& out) const;
  void assign(std::int32_t v, const std::vector<std::int32_t>& leaves);
  std::size_t bytes() const { return lists_.bytes(); }

 private:
  VertexLists lists_;
};

// Is the image stratum `mats` (kOutside standing for the background) inside the
// closed union of `leaves` one disk (two materials) or one arc (three)?
// Refuses, conservatively, unions of more than 32768 voxels.
bool single_manifold(const octree::LinearTree<3>& tree, const octree::RootedGrid<3>& image,
                     const std::vector<std::int32_t>& leaves, const std::vector<std::int32_t>& mats, Label background);

}  // namespace hord::decimate
