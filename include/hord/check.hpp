// `hord check`: measures any tetrahedral (3D) or triangle (2D) mesh against the
// label image it claims to represent: validity, quality, two-sided fidelity
// per material, and topological invariants (see topology.hpp).
//
// Geometry is measured in "u-space": world coordinates divided by the
// measuring cell size (the image's smallest spacing), axes along the image's
// index axes, origin at the image's corner. One u unit is one voxel of the
// isotropic grid; distances are reported in voxels and in world units.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hord/image.hpp"
#include "hord/mesh.hpp"
#include "hord/topology.hpp"

namespace hord {

namespace detail {
template <int D>
struct FidelityReference;
}

struct CheckOptions {
  std::optional<double> angle;          // required minimum angle, degrees
  std::optional<double> h_im, h_mi;     // required bounds on h(I,M), h(M,I)
  bool mm = false;                      // bounds are in world units, not voxels
  std::int32_t background = 0;          // label not meshed (outside the image too)
  double tolerance = 0.01;              // Hausdorff bracket width, voxels
  // Measure against the native (possibly anisotropic) voxels, the user's own
  // (default), or, when false, against the isotropic nearest-neighbour
  // resampling the octree is built on (`--resampled`). Identical for isotropic
  // images and for integer spacing ratios.
  bool native = true;
  bool fidelity = true, topology = true;  // allow skipping the costly parts
  std::function<void(const std::string& stage, double fraction)> progress;
  // Required bound on the length of every edge (voxels of the smallest
  // spacing, or world units with mm).
  std::optional<double> max_edge;
  // The image's invariants on its native voxels, if already computed with
  // image_topology (hord mesh's refinement does): they depend on the image
  // and the background alone. Unset: computed here.
  std::optional<TopologyInvariants> image_topology;
  // The native voxel faces with this background, if already built
  // (detail::fidelity_reference; hord mesh's refinement certified against
  // them and passes them on): used for fidelity, not computed again. They
  // must outlive the check. Null: computed here.
  const detail::FidelityReference<2>* reference_2d = nullptr;
  const detail::FidelityReference<3>* reference_3d = nullptr;
};

struct MaterialVolume {
  std::int32_t label = 0;
  double mesh = 0, image = 0;  // world units (e.g. mm^3, or mm^2 in 2D)
};

struct ValidityReport {
  std::int64_t points = 0, cells = 0, unused_points = 0;
  std::int64_t inverted = 0;            // negative orientation in world space
  std::int64_t degenerate = 0;          // zero volume (exact on lattices, else within rounding)
  std::int64_t repeated_vertex = 0;     // a cell using a point twice
  std::int64_t duplicate_cells = 0;     // same vertex set as an earlier cell
  std::int64_t nonmanifold_facets = 0;  // facets shared by three or more cells
  std::int64_t folded_facets = 0;       // facets shared by two cells on the same side
  std::int64_t boundary_facets = 0;     // facets used once
  std::int64_t cracks = 0;              // facets used once whose outside is inside another cell
  std::int64_t boundary_intersections = 0;  // pairs of disjoint boundary facets that intersect
  bool lattice = false;                 // all points on the 1/1024-voxel lattice: predicates exact
  std::vector<MaterialVolume> volumes;
  std::vector<std::string> examples;    // a few offending cells, for the report
  bool valid() const {
    return inverted + degenerate + repeated_vertex + duplicate_cells + nonmanifold_facets + folded_facets + cracks +
               boundary_intersections == 0;
  }
};

struct QualityReport {
  bool dihedral = true;                 // 3D: dihedral angles; 2D: triangle angles
  double min_angle = 0, max_angle = 0;  // degrees, exact per cell
  std::int64_t angles = 0;
  std::vector<std::pair<double, double>> percentiles;  // (percent, degrees), 0.1° resolution
  std::vector<std::pair<double, std::int64_t>> cells_below;  // (threshold, cells with an angle below it)
  std::vector<std::int64_t> histogram;  // 180 bins of 1° over all angles
};

// Edge lengths over every edge of every cell (background cells included, when
// the mesh has them).
struct EdgeReport {
  std::int64_t edges = 0;               // distinct edges
  double min_voxels = 0, max_voxels = 0;  // voxels of the smallest spacing
  double min_world = 0, max_world = 0;
  std::array<double, 3> longest_from{}, longest_to{};  // world end points of a longest edge
};

struct DirectedDistance {
  double lo = 0, hi = 0;                // voxels; the true value lies in [lo, hi]
  std::array<double, 3> where{};        // world position of the point realising lo
  bool defined = true;                  // false when the source set is empty
  bool infinite = false;                // source non-empty, target empty
};

struct MaterialFidelity {
  std::int32_t label = 0;
  DirectedDistance mesh_to_image;       // h(M_L, I_L)
  DirectedDistance image_to_mesh;       // h(I_L, M_L)
};

struct FidelityReport {
  double tolerance = 0;                 // voxels: hi - lo never exceeds it
  double voxel = 1;                     // world size of one voxel unit
  std::vector<MaterialFidelity> materials;
  DirectedDistance worst_mesh_to_image, worst_image_to_mesh;
};

struct CheckReport {
  int dim = 3;
  std::string reference;                // what the mesh was measured against
  ValidityReport validity;
  QualityReport quality;
  EdgeReport edges;
  bool fidelity_measured = false, topology_measured = false;
  FidelityReport fidelity;
  TopologyInvariants image_topology, mesh_topology;
  std::vector<std::string> topology_mismatches;
  std::vector<std::string> failures;    // everything that fails a requested bound or invariant
  bool bounds_requested = false;
  std::vector<std::pair<std::string, double>> seconds;  // per stage
  bool passed() const { return failures.empty(); }
};

template <int D>
CheckReport check_mesh(const LabelImage<D>& image, const Mesh<D>& mesh, const CheckOptions& options);

nlohmann::json to_json(const CheckReport& report);
std::string to_text(const CheckReport& report);
// An SVG bar chart of the angle histogram.
std::string histogram_svg(const QualityReport& quality);

}  // namespace hord
