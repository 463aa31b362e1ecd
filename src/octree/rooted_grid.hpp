// The isotropic label grid seen from the octree root: voxel p (root-local,
// non-negative) is grid cell origin + p; everything outside the grid is
// background. Lattice points of the tree live in half-voxel units
// (`Lattice`), so leaf centres of one-voxel leaves are integers too.
#pragma once
#include <array>
#include <cstdint>

#include "hord/iso_grid.hpp"
#include "octree/linear_tree.hpp"

namespace hord::octree {

template <int D>
using Lattice = std::array<std::int32_t, D>;  // half-voxel units, root-local

// A 3D lattice point packed in 21 bits per coordinate, x highest: the integer
// order is the lexicographic order of the points (root-local coordinates are
// in [0, 2^21)), so sorting keys sorts the points, at a fraction of the cost.
inline std::uint64_t ordered_key(const Lattice<3>& p) {
  return static_cast<std::uint64_t>(p[0]) << 42 | static_cast<std::uint64_t>(p[1]) << 21 | static_cast<std::uint64_t>(p[2]);
}
inline Lattice<3> from_ordered_key(std::uint64_t k) {
  constexpr std::uint64_t m = (std::uint64_t(1) << 21) - 1;
  return {static_cast<std::int32_t>(k >> 42), static_cast<std::int32_t>((k >> 21) & m), static_cast<std::int32_t>(k & m)};
}

template <int D>
struct RootedGrid {
  const IsoGrid<D>* grid = nullptr;
  IVec<D> origin{};  // grid index of root-local voxel 0
  Label background = 0;

  Label at(const Point<D>& p) const {
    IVec<D> j{};
    for (int a = 0; a < D; ++a) j[a] = origin[a] + p[a];
    return grid->at_or(j, background);
  }
  // at() of the n voxels p, p + e0, ..., into out.
  void row(const Point<D>& p, std::int32_t n, Label* out) const {
    IVec<D> j{};
    for (int a = 0; a < D; ++a) j[a] = origin[a] + p[a];
    grid->row_or(j, n, background, out);
  }
  // u-space (iso cell corners at integers) of a half-voxel lattice point.
  Vec<D> to_u(const Lattice<D>& l) const {
    Vec<D> u{};
    for (int a = 0; a < D; ++a) u[a] = static_cast<double>(origin[a]) + 0.5 * l[a];
    return u;
  }
};

}  // namespace hord::octree
