// HORD §3.2: fill every leaf with the cones from its centre over the fan
// triangulation of its minimal faces. Each tetrahedron (leaf centre, face
// centre, v, w) takes the leaf's label on that face sector, so the interfaces
// of the filled mesh are exactly the surface of §3.1, and conformity follows
// from every minimal face being triangulated once for both of its leaves.
#pragma once
#include <vector>

#include "surface/analysis.hpp"

namespace hord::fill {

struct LatticeTets {
  std::vector<octree::Lattice<3>> points;  // half-voxel lattice, root-local
  std::vector<std::array<std::int32_t, 4>> tets;  // positively oriented
  std::vector<Label> labels;
};

// Background tetrahedra are kept only with keep_background.
LatticeTets fill_octree(const surface::LinearTree<3>& tree, const surface::Analysis& analysis, Label background,
                        bool keep_background);

}  // namespace hord::fill
