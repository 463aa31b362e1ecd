// Two-sided Hausdorff distance per material between the mesh boundary M_L and
// the image boundary I_L, each direction separately, with a certified bracket.
//
// Both sets are unions of closed primitives: I_L of axis-aligned voxel faces,
// M_L of mesh facets. For h(A, B) = max over a in A of d(a, B) the engine
// splits A's primitives into pieces and bounds d over each piece:
//   lower: d at sample points (exact up to rounding);
//   upper: d(·, C) for any convex C ⊂ B is convex, so max over the piece is at
//          its corners; C ranges over single primitives, rectangles of voxel
//          faces, and coplanar pairs of facets with a convex union. Also the
//          Lipschitz bound d(centre) + radius.
// Pieces are refined until upper ≤ (global lower) + tolerance, so the reported
// bracket [lo, hi] satisfies hi − lo ≤ tolerance, and exact zeros (a mesh on
// the voxel faces) come out as exactly 0.
#pragma once
#include <cstdint>
#include <vector>

#include "check/boundary_elements.hpp"
#include "hord/check.hpp"

namespace hord::detail {

template <int D>
struct HausdorffInput {
  const IsoGrid<D>* grid = nullptr;        // image labels on the measurement grid
  Vec<D> scale{};                          // u-space size of a grid cell per axis
  const std::vector<ImageFace<D>>* faces = nullptr;
  const std::vector<Vec<D>>* points = nullptr;  // mesh points in u-space
  const std::vector<MeshFacet<D>>* facets = nullptr;
  // Points rounded to integers (u * kPredicateScale) for exact coplanarity and
  // convexity tests; `pair_slack` bounds what that rounding can hide (0 when
  // the rounding is exact, i.e. the mesh is on the lattice).
  const std::vector<std::array<std::int64_t, D>>* ipoints = nullptr;
  double pair_slack = 0;
  Label background = 0;
  double tolerance = 0.01;                 // in u units (voxels)
};

inline constexpr double kLatticeDenominator = 1024.0;

template <int D>
std::vector<MaterialFidelity> hausdorff_per_material(const HausdorffInput<D>& in);

}  // namespace hord::detail
