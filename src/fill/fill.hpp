// HORD §3.2: fill every leaf with the cones from one apex (its centre, or
// one of two corners) over the triangulation of its minimal faces. Each tetrahedron takes the leaf's label
// on that face sector, so the interfaces of the filled mesh cover exactly the
// surface of §3.1, and conformity follows from every minimal face being
// triangulated once, the same way, for both of its leaves.
//
// Two economies keep the fill small (decimation's cost grows with it): a
// plain minimal face (four corners, one label pair) is two triangles split by
// the diagonal through its lowest corner, not a fan of four from its centre;
// and a one-material leaf whose three sides at its lowest (or highest) corner
// are single plain faces is the cone from that corner, without a centre.
// Neither changes a material's boundary as a point set, nor its topology.
#pragma once
#include <array>
#include <limits>
#include <vector>

#include "surface/analysis.hpp"

namespace hord::fill {

struct LatticeTets {
  std::vector<octree::Lattice<3>> points;  // half-voxel lattice, root-local
  std::vector<std::array<std::int32_t, 4>> tets;  // positively oriented
  std::vector<Label> labels;
};

// A minimal face drawn as two triangles: four ring vertices (no side
// midpoint) and one pair type on every sector.
bool plain_face(const surface::FaceFan& fan);

// Where a leaf's cone has its apex: the centre, or (for one material) a
// corner whose three sides are single plain faces; then the leaf is the cone
// from that corner over its three far sides (with six plain sides: the six
// Kuhn tetrahedra of the cube). Only the lowest and the highest corner lie on
// the diagonals of plain faces. A quarter face (the neighbour across is
// smaller) on a far side must be plain: a corner's cone over a quarter fan
// would fall below the stencils' 35.26°. (On the analysed trees this clause is
// a guard: a quartered far side splits the edges it shares with the near
// sides, which then have side midpoints and are not plain.)
struct SideFace {
  bool high;   // on one of the leaf's three high sides (x, y or z at its far end)
  bool whole;  // the side's only minimal face (the neighbour across is not smaller)
  bool plain;  // drawn as two triangles
};
enum class Apex { centre, lowest_corner, highest_corner };
Apex cone_apex(const std::vector<SideFace>& faces, bool one_material);

// Leaf i's tetrahedra (unoriented, with labels), background ones dropped
// unless keep_background. Under an edge bound (iso voxels) a face diagonal or
// a cube diagonal longer than it is not drawn: that face keeps its fan, that
// leaf its centre (whose edges are at most the leaf's size).
struct LeafTet {
  std::array<octree::Lattice<3>, 4> v;
  Label label;
};
void leaf_tets(const surface::LinearTree<3>& tree, const surface::Analysis& analysis, std::size_t leaf, Label background,
               bool keep_background, double max_edge, std::vector<LeafTet>& out);

// Background tetrahedra are kept only with keep_background.
LatticeTets fill_octree(const surface::LinearTree<3>& tree, const surface::Analysis& analysis, Label background,
                        bool keep_background, double max_edge = std::numeric_limits<double>::infinity());

}  // namespace hord::fill
