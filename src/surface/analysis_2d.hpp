// The quadtree counterpart of analysis.hpp (HORD §3.1 in 2D): which leaves of
// a balanced quadtree must split, and the coarse boundary cycle of each leaf.
//
// - A minimal side (the side of the smaller of two leaves) carries the label
//   pairs (below, above) of its pixels; along it they may change at most once
//   (else the leaves as small as the side split). Its coarse pattern is one
//   piece with one pair, or, when the pair changes and the side is a full side
//   of both leaves, two halves split at the midpoint. On a side that is not full
//   for the bigger leaf the change moves to the side's lower end (the piece
//   takes the upper end's pair), so the fill never uses a quarter point: every
//   fill triangle is a right isosceles triangle (45°, the 2D stencil bound).
//   Both leaves compute the pattern from the same pixels, so the surface is
//   watertight by construction.
// - A leaf holds at most two labels. With two, its coarse cycle has exactly two
//   label changes (each label one arc; the surface inside is the two spokes
//   from the centre), and its pixels satisfy the 2D single manifold condition:
//   no pinch vertex, each label one 4-connected piece, two label changes along
//   the boundary, so the image boundary inside is one open chain.
// One-pixel leaves never split: their surface is the pixel sides themselves.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "octree/label_summary.hpp"
#include "octree/rooted_grid.hpp"

namespace hord::surface {

// One piece of a leaf's boundary cycle, counter-clockwise: from -> to (half
// pixel lattice), the leaf's label on it and the label across.
struct Piece2 {
  octree::Lattice<2> from, to;
  Label inner, outer;
  std::int32_t side_length;  // pixels, of the minimal side it lies on
  std::int64_t across;       // leaf across the side, -1 outside the root
};

struct SplitReasons2 {
  std::int64_t materials = 0, sides = 0, arcs = 0, manifold = 0;
};

struct Analysis2 {
  std::vector<octree::LabelSet> leaf_labels;
  std::vector<std::uint32_t> first;  // leaf i's cycle: pieces[first[i] .. first[i+1])
  std::vector<Piece2> pieces;
  std::vector<char> split;           // per leaf
  SplitReasons2 reasons;
  std::size_t splits() const;
};

// The coarse pattern of the minimal side normal to `axis` whose lowest corner is
// voxel corner p, `length` pixels long; `full` when it is a full side of every
// leaf touching it. v[0..n] are its vertices in increasing order, pair[k] the
// (below, above) labels of piece v[k] -> v[k+1]; ok false when the pixel pairs
// change more than once along it.
struct SidePattern {
  int n = 1;
  std::array<octree::Lattice<2>, 3> v{};
  std::array<std::array<Label, 2>, 2> pair{};
  bool ok = true;
};
SidePattern side_pattern(const octree::RootedGrid<2>& g, int axis, const octree::Point<2>& p, std::int32_t length,
                         bool full);

// Analyses every leaf (parallel); the cycles are filled for every leaf.
Analysis2 analyse_2d(const octree::LinearTree<2>& tree, const octree::RootedGrid<2>& grid,
                     const octree::LabelPyramid<2>& pyramid);

// The centre of leaf i on the half-pixel lattice.
octree::Lattice<2> leaf_centre(const octree::LinearTree<2>& tree, std::size_t i);

// The waterproof boundary: spokes from the centre of each two-label leaf to the
// two points where its cycle changes label, and the side pieces whose two sides
// differ. sides[k] = {smaller label, larger label}; segment k runs so that its
// right-hand normal points from sides[k][0] into sides[k][1].
struct LatticeSurface2 {
  std::vector<octree::Lattice<2>> points;
  std::vector<std::array<std::int32_t, 2>> segments;
  std::vector<std::array<Label, 2>> sides;
  std::vector<std::array<std::int64_t, 2>> owners;  // leaves to split when it violates fidelity
};
LatticeSurface2 build_surface_2d(const octree::LinearTree<2>& tree, const Analysis2& an);

}  // namespace hord::surface
