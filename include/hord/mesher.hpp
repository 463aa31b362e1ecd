// `hord mesh`: refine (HORD §3.1) -> fill (§3.2) -> decimate (§3.3).
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "hord/check.hpp"
#include "hord/error.hpp"
#include "hord/image.hpp"
#include "hord/mesh.hpp"
#include "hord/surface.hpp"

namespace hord {

// The smallest dihedral angle any tetrahedron of the fill can have (a theorem
// of the stencils, enumerated in tests): cones from a leaf centre over the fan
// of a minimal face from its centre, or of a sub-face from its centre.
inline constexpr double kFillDihedralBound = 35.264389682754654;  // arctan(1/sqrt(2)), degrees
// In 2D every fill triangle is right isosceles: the smallest angle is 45°.
inline constexpr double kFillAngleBound2D = 45.0;

struct MeshOptions {
  double angle = 19.47;           // required minimum (dihedral) angle, degrees (<= kFillDihedralBound, 2D: kFillAngleBound2D)
  double h_im = 1.0, h_mi = 1.0;  // Hausdorff bounds
  bool mm = false;                // bounds in world units
  bool decimate = true;
  Label background = 0;
  bool keep_background = false;   // also output the background cells (labelled)
  bool verify = true;             // run hord check on the result and report it
  // Edge (voxels, a power of two >= 8) of the blocks the decimation runs in
  // parallel: the mesh depends on it, never on the number of threads.
  std::int32_t decimate_block = 32;
  std::function<void(const std::string& stage, double fraction)> progress;
  // Bound on the length of every output edge (voxels of the smallest spacing,
  // or world units with mm; at least one voxel): octree leaves are at most the
  // largest power of two within it, and no collapse makes a longer edge.
  std::optional<double> max_edge;
  // Where the whole fill's topology is verified against the image's (with
  // verify; without it, always in refinement). deferred: by the final check
  // alone (the decimation preserves the fill's topology, so a fill that
  // differed shows there); if that check finds a topology mismatch, the image
  // is meshed again with refinement's verification (MeshResult::reverified).
  // refinement: before the fill, as without verify.
  enum class TopologyVerification { deferred, refinement };
  TopologyVerification topology_verification = TopologyVerification::deferred;
  // For tests: take the first final check as a topology mismatch (to
  // exercise the second meshing).
  bool simulate_topology_mismatch = false;
};

// D = 3: tetrahedra, surface triangles, octree; D = 2: triangles, boundary
// segments, quadtree.
template <int D>
struct MeshResultOf {
  Mesh<D> mesh;                   // world coordinates, positively oriented
  OctreeSummary octree;
  std::int64_t surface_facets = 0;                   // triangles (3D) or segments (2D) of the refined surface
  std::int64_t filled_cells = 0, filled_points = 0;  // before decimation
  struct Decimation {
    std::int64_t attempts = 0, accepted = 0, rejected_stratum = 0, rejected_link = 0, rejected_quality = 0,
                 rejected_mesh_to_image = 0, rejected_image_to_mesh = 0, rejected_manifold = 0, rejected_embedding = 0;
    int passes = 0;
    std::int64_t deferred = 0;  // attempts that reached outside their parallel block, retried later
    std::int64_t rejected_edge_length = 0;  // would have made an edge longer than max_edge
    std::int64_t repeats_skipped = 0;       // edges queued twice and popped in a row: tried once
  } decimation;
  std::vector<std::pair<std::int32_t, std::int64_t>> cells_per_material;
  std::vector<std::pair<std::string, double>> seconds;
  std::vector<std::pair<std::string, double>> seconds_refine;  // refinement by step (analysis, surface, fidelity, verify, ...)
  struct DecimationCost {
    std::vector<std::pair<std::string, double>> seconds, by_outcome, by_step;
    std::int64_t bytes = 0;
  } decimation_cost;
  std::optional<CheckReport> verification;  // with verify
  // The final check found a topology mismatch with the verification deferred,
  // and this is the result of meshing again with refinement's verification.
  bool reverified = false;
  std::int64_t peak_rss_kb = 0;
  std::vector<std::pair<std::string, std::int64_t>> peak_rss_kb_after;  // peak memory so far, after each stage
};
using MeshResult = MeshResultOf<3>;
using MeshResult2 = MeshResultOf<2>;

Result<MeshResult> make_mesh(const Image3& image, const MeshOptions& options);
Result<MeshResult2> make_mesh(const Image2& image, const MeshOptions& options);

template <int D>
nlohmann::json to_json(const MeshResultOf<D>& result, const MeshOptions& options);

}  // namespace hord
