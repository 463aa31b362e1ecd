// The waterproof surface of an analysed octree: fan triangles from the centre
// of every two-material leaf over the cycle separating its materials on its
// surface, plus the face sectors whose two sides carry different labels.
#pragma once
#include <vector>

#include "surface/analysis.hpp"

namespace hord::surface {

struct LatticeSurface {
  std::vector<Lattice<3>> points;                  // half-voxel lattice, root-local
  std::vector<std::array<std::int32_t, 3>> tris;
  std::vector<std::array<Label, 2>> sides;         // sides[0] < sides[1]; oriented from 0 into 1
  // Leaves to split if the triangle violates fidelity: the fan's leaf, or the
  // leaves on both sides of the face sector (those as small as the face).
  std::vector<std::array<std::int64_t, 2>> owners;
};

LatticeSurface build_surface(const LinearTree<3>& tree, const Analysis& an);

}  // namespace hord::surface
