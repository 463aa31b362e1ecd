// Which Hausdorff bounds refinement can meet against the native voxels. On a
// non-integer spacing ratio the native voxel planes are not on the isotropic
// lattice: a bound below the lattice offset (lattice_offset_bound) may be out
// of reach, and a bound below what the isotropic voxel surface achieves
// (resampling_distance) certainly is (H = 0 there would mean "exactly the native
// boundary"). Such bounds are refused with the smallest bound that is
// guaranteed, instead of refining forever or producing a mesh that misses them.
#pragma once
#include <string>

#include "hord/iso_grid.hpp"

namespace hord::surface {

// The smallest bound (u units, rounded up to 0.01) refinement always meets.
template <int D>
double smallest_guaranteed_bound(const IsoGrid<D>& iso);

// The error for bounds (u units) that cannot be met. With world_unit > 0 (the
// user's bounds are in world units, --mm, world_unit per u unit) it gives the
// bounds, and the smallest one that works, in world units.
template <int D>
std::string unreachable_bound_message(const IsoGrid<D>& iso, double h_im, double h_mi, double world_unit = 0);

// Throws Failure(unreachable_bound_message) when a bound is certainly out of reach.
template <int D>
void require_reachable_bounds(const IsoGrid<D>& iso, double h_im, double h_mi, Label background, double world_unit = 0);

}  // namespace hord::surface
