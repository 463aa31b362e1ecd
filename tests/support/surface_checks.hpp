// Properties of an interface surface against its image, for tests:
// watertightness per material, two-sided Hausdorff per material (hord check's
// engine) and interface/boundary topology against the image's.
#pragma once
#include <string>
#include <vector>

#include "hord/check.hpp"
#include "hord/image.hpp"
#include "hord/mesh.hpp"

namespace hord::test {

struct SurfaceCheck {
  std::int64_t open_edges = 0;       // (material, edge) pairs whose oriented uses do not cancel
  std::int64_t degenerate = 0;       // triangles with repeated points
  std::vector<MaterialFidelity> fidelity;
  double h_mi = 0, h_im = 0;         // worst upper bounds, voxels
  std::vector<std::string> topology_mismatches;  // interfaces and material boundaries
  bool ok(double bound, double tol) const {
    return open_edges == 0 && degenerate == 0 && h_mi <= bound + tol && h_im <= bound + tol && topology_mismatches.empty();
  }
  std::string summary() const;
};

SurfaceCheck check_surface(const Image3& image, const InterfaceMesh<3>& surface, Label background = 0,
                           double tolerance = 0.01);

// make_surface at bound h (both sides), then check_surface must pass; a gtest
// failure names `what`. With `print`, one line of leaves, triangles, distances.
void expect_surface_good(const Image3& image, double h, const std::string& what, bool print = false);

}  // namespace hord::test
