// The isotropic lattice that meshing guarantees refer to.
//
// Guarantees hold in world space, so an anisotropic image is seen on an
// isotropic grid whose cell is the smallest voxel spacing (the paper's
// resampling, nearest neighbour for labels). This is an index mapping, not a
// resampled copy: memory is the image's own labels plus one table per axis.
//
// Cell j of axis a covers [j, j+1] in "u-space" (world units / cell size, origin
// at the image's corner, axes along the image's index axes) and takes the label
// of native voxel min(floor((j + ½) · cell / spacing_a), dims_a - 1). The grid has
// round(dims_a · spacing_a / cell) cells along axis a. For an isotropic image
// the map is the identity.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "hord/image.hpp"

namespace hord {

template <int D>
struct IsoGrid {
  const LabelImage<D>* image = nullptr;
  IVec<D> dims{};                               // cells per axis
  double cell = 1.0;                            // world size of a cell (smallest spacing)
  std::array<std::vector<std::int32_t>, D> map;  // iso index -> native index, per axis
  bool identity = true;                         // no resampling (isotropic image)
  Vec<D> ratio{};                               // native voxel size in cells per axis (>= 1; see native_ratio)
  Frame<D> frame;                               // world frame of the iso cells (ITK convention)

  std::int64_t size() const {
    std::int64_t n = 1;
    for (auto d : dims) n *= d;
    return n;
  }
  bool inside(const IVec<D>& j) const {
    for (int a = 0; a < D; ++a)
      if (j[a] < 0 || j[a] >= dims[a]) return false;
    return true;
  }
  // Label of iso cell j (must be inside).
  Label at(const IVec<D>& j) const {
    if (identity) return image->at(j);
    IVec<D> i{};
    for (int a = 0; a < D; ++a) i[a] = map[a][static_cast<std::size_t>(j[a])];
    return image->at(i);
  }
  Label at_or(const IVec<D>& j, Label outside) const { return inside(j) ? at(j) : outside; }
  // at_or of the n cells j, j + e0, ..., j + (n - 1) e0, into out: the row's
  // other coordinates are tested and mapped once.
  void row_or(const IVec<D>& j, std::int32_t n, Label outside, Label* out) const {
    std::int64_t base = 0;  // native index of the row's cell x = 0
    for (int a = D - 1; a >= 1; --a) {
      if (j[a] < 0 || j[a] >= dims[a]) {
        std::fill(out, out + n, outside);
        return;
      }
      base = base * image->dims[a] + (identity ? j[a] : map[a][static_cast<std::size_t>(j[a])]);
    }
    base *= image->dims[0];
    const Label* row = image->labels.data() + base;
    for (std::int32_t k = 0; k < n; ++k) {
      const std::int64_t x = j[0] + k;
      out[k] = x < 0 || x >= dims[0] ? outside : row[identity ? x : map[0][static_cast<std::size_t>(x)]];
    }
  }

  // u-space (iso cell corners at integers) <-> world.
  Vec<D> u_to_world(const Vec<D>& u) const {
    Vec<D> idx{};
    for (int a = 0; a < D; ++a) idx[a] = u[a] - 0.5;
    return frame.to_world(idx);
  }
  Vec<D> world_to_u(const Vec<D>& w) const {
    Vec<D> idx = frame.to_index(w);
    for (int a = 0; a < D; ++a) idx[a] += 0.5;
    return idx;
  }
};

template <int D>
IsoGrid<D> make_iso_grid(const LabelImage<D>& image);

// The native voxels of iso's image as a grid (the identity map). Its topology
// is the iso grid's: nearest-neighbour resampling is monotone and onto along
// each axis, so it subdivides every voxel into a box of cells (a test holds
// the invariants of the two to agreeing); and it has fewer cells.
template <int D>
IsoGrid<D> native_grid(const IsoGrid<D>& iso) {
  IsoGrid<D> g = iso;
  if (iso.identity) return g;
  g.dims = iso.image->dims;
  g.identity = true;
  g.ratio.fill(1.0);
  for (auto& m : g.map) m.clear();
  g.frame = iso.image->frame;
  return g;
}

// The size of a native voxel along axis a in cells: spacing_a / cell, taken as
// the nearest integer when it is within 1e-6 of it (relative; the same
// tolerance that calls an image isotropic), since spacings are stored rounded
// (0.3 / 0.1 is 2.9999999999999996 in doubles, meant as 3).
double native_ratio(double spacing, double cell);

}  // namespace hord
