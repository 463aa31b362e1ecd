#include "surface/fidelity_feasibility.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "check/fidelity_reference.hpp"
#include "hord/error.hpp"

namespace hord::surface {

template <int D>
double smallest_guaranteed_bound(const IsoGrid<D>& iso) {
  const double e = detail::lattice_offset_bound(iso);
  // Certification refines pieces to a radius of 5e-4 and keeps a margin below
  // the bound (certify_limit): 0.002 above the offset always certifies.
  return e == 0.0 ? 0.0 : std::ceil((e + 0.002) * 100.0) / 100.0;
}

template <int D>
std::string unreachable_bound_message(const IsoGrid<D>& iso, double h_im, double h_mi, double world_unit) {
  const double h = std::min(h_im, h_mi), e = detail::lattice_offset_bound(iso), x = smallest_guaranteed_bound(iso);
  if (world_unit > 0) {
    // In the user's units, rounded up to 0.01 (so that it still works once divided back).
    const double xw = std::ceil(x * world_unit * 100.0 - 1e-9) / 100.0;
    return fmt::format(
        "Hausdorff bound {:g} (world units) cannot be met against the native voxels: their spacing ratios are not "
        "integers, so on the isotropic lattice of cell {:g} (which the octree is built on) their boundary can only be "
        "represented within {:g} world units; use --hausdorff {:g} or more (world units, with --mm)",
        h * world_unit, iso.cell, e * world_unit, xw);
  }
  return fmt::format(
      "Hausdorff bound {:g} cannot be met against the native voxels: their spacing ratios are not integers, so on "
      "the isotropic lattice of cell {:g} (which the octree is built on) their boundary can only be represented "
      "within {:g} voxels; use --hausdorff {:g} or more",
      h, iso.cell, e, x);
}

template <int D>
void require_reachable_bounds(const IsoGrid<D>& iso, double h_im, double h_mi, Label background, double world_unit) {
  const double h = std::min(h_im, h_mi);
  if (h >= smallest_guaranteed_bound(iso)) return;
  // Below the offset: feasible only if the isotropic voxel surface itself is
  // within the bound (a coarser surface may still fail; refinement reports it).
  const double d0 = detail::resampling_distance(iso, background);
  if (h < d0 - 1e-3 || (h == 0.0 && d0 > 0.0)) throw Failure(unreachable_bound_message(iso, h_im, h_mi, world_unit));
}

template double smallest_guaranteed_bound(const IsoGrid<2>&);
template double smallest_guaranteed_bound(const IsoGrid<3>&);
template std::string unreachable_bound_message(const IsoGrid<2>&, double, double, double);
template std::string unreachable_bound_message(const IsoGrid<3>&, double, double, double);
template void require_reachable_bounds(const IsoGrid<2>&, double, double, Label, double);
template void require_reachable_bounds(const IsoGrid<3>&, double, double, Label, double);

}  // namespace hord::surface
