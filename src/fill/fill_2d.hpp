// HORD §3.2 in 2D: every leaf of the quadtree is the fan of triangles from its
// centre over the pieces of its boundary cycle; triangle (centre, from, to)
// takes the leaf's label on that piece. Every minimal side is subdivided the
// same way for both of its leaves, so the mesh is conforming, and its
// interfaces are exactly the surface of analysis_2d. Every triangle is a right
// isosceles triangle (a corner or side midpoint of the leaf, the next one, the
// centre): the minimum angle is 45° (kFillAngleBound2D in hord/mesher.hpp).
#pragma once
#include <array>
#include <vector>

#include "surface/analysis_2d.hpp"

namespace hord::fill {

struct LatticeTris {
  std::vector<octree::Lattice<2>> points;          // half-pixel lattice, root-local
  std::vector<std::array<std::int32_t, 3>> tris;  // counter-clockwise
  std::vector<Label> labels;
};

// Background triangles are kept only with keep_background. Deterministic.
LatticeTris fill_quadtree(const octree::LinearTree<2>& tree, const surface::Analysis2& analysis, Label background,
                          bool keep_background);

}  // namespace hord::fill
