// The boundary that fidelity refers to. The user's bound is on the distance to
// *their* voxels: by default the native (possibly anisotropic) voxel faces,
// which on a non-integer spacing ratio do not lie on the isotropic lattice the
// octree is built on. `hord check --resampled` measures against the isotropic
// nearest-neighbour resampling instead (identical when the ratios are integers).
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "check/boundary_elements.hpp"
#include "geometry/distance.hpp"
#include "hord/iso_grid.hpp"

namespace hord::detail {

template <int D>
struct FidelityReference {
  IsoGrid<D> grid;                  // the voxels of the reference (native: the image's own, identity map)
  Vec<D> scale{};                   // u-space size of one of those voxels per axis
  std::vector<ImageFace<D>> faces;  // faces between different labels, in the reference's voxel indices
  bool native = true;
  Vec<D> offsets{};                 // lattice_offsets of a native reference on a resampled lattice, else 0

  // u-space rectangle (segment in 2D) of face f.
  geom::BoxFace<D> rect(const ImageFace<D>& f) const {
    geom::BoxFace<D> r;
    r.axis = f.axis;
    r.c = static_cast<double>(f.p[f.axis]) * scale[f.axis];
    for (int b = 0; b < D; ++b) {
      if (b == f.axis) {
        r.lo[b] = r.hi[b] = r.c;
      } else {
        r.lo[b] = static_cast<double>(f.p[b]) * scale[b];
        r.hi[b] = static_cast<double>(f.p[b] + 1) * scale[b];
      }
    }
    return r;
  }
  // The largest diameter of a face.
  double face_diameter() const;
};

// Face r cut at the integer planes of u-space (the isotropic lattice) along
// its tangent axes: f(piece) for each piece. Each piece lies in one lattice
// column, so a surface made of lattice faces can certify it exactly (a bound
// of 0 on integer spacing ratios); on the lattice itself a face is one piece.
template <int D, class F>
void for_each_lattice_piece(const geom::BoxFace<D>& r, F&& f) {
  std::array<std::vector<double>, D> cuts;
  for (int a = 0; a < D; ++a) {
    if (a == r.axis) continue;
    cuts[a].push_back(r.lo[a]);
    for (double x = std::floor(r.lo[a]) + 1; x < r.hi[a]; x += 1) cuts[a].push_back(x);
    cuts[a].push_back(r.hi[a]);
  }
  std::array<std::size_t, D> k{};
  while (true) {
    geom::BoxFace<D> p = r;
    for (int a = 0; a < D; ++a)
      if (a != r.axis) p.lo[a] = cuts[a][k[a]], p.hi[a] = cuts[a][k[a] + 1];
    f(p);
    int a = 0;
    for (; a < D; ++a) {
      if (a == r.axis) continue;
      if (++k[a] + 1 < cuts[a].size()) break;
      k[a] = 0;
    }
    if (a == D) break;
  }
}

// `native`: the image's voxels (scale = spacing / cell); otherwise the
// isotropic grid itself (scale 1).
template <int D>
FidelityReference<D> fidelity_reference(const IsoGrid<D>& iso, Label background, bool native = true);

// Per axis, the largest distance (u units) between a native voxel plane k·r
// and the isotropic plane the resampling moves it to. The resampling is the
// image of the native voxels under a monotone piecewise-linear map that moves
// no point farther than this along each axis, so the isotropic voxel boundary
// is within |offsets| (Euclidean) of the native one, both ways, per material.
template <int D>
Vec<D> lattice_offsets(const IsoGrid<D>& iso);
template <int D>
double lattice_offset_bound(const IsoGrid<D>& iso);

// The two-sided distance, worst over materials and both directions, between
// the isotropic voxel boundary and the native one (certified upper bound, u
// units): what a surface made of isotropic voxel faces achieves. 0 when the
// grid is the image's own or the ratios are integers.
template <int D>
double resampling_distance(const IsoGrid<D>& iso, Label background, double tolerance = 1e-3);

// A bound certified below `h` by the floating-point engine is a bound below
// `h` in exact arithmetic: the engine's distances are computed from
// coordinates below 2^21 with relative rounding error ~1e-15, so a margin of
// 1e-9 voxels (plus 1e-12 relative) covers them many times over. A bound of 0
// stays 0: on lattice and integer-ratio references the computation is exact.
inline double certify_limit(double h) { return h > 0 ? h - 1e-9 - 1e-12 * h : 0.0; }

}  // namespace hord::detail
