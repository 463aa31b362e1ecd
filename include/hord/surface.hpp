// HORD §3.1: the octree whose leaves carry a waterproof surface that is within
// the two-sided Hausdorff bounds of every material's image boundary and is
// equivalent to it cell by cell (so homeomorphic, per material and interface).
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "hord/error.hpp"
#include "hord/image.hpp"
#include "hord/mesh.hpp"

namespace hord {

struct SurfaceOptions {
  double h_im = 1.0, h_mi = 1.0;  // bounds on h(I,M) and h(M,I)
  bool mm = false;                // bounds in world units instead of voxels (of the smallest spacing)
  Label background = 0;
  std::function<void(const std::string& stage, double fraction)> progress;
};

struct OctreeSummary {
  int rounds = 0;
  std::int64_t leaves = 0;
  std::vector<std::int64_t> leaves_per_level;  // index = level (leaf side 2^level voxels)
  std::int64_t two_material_leaves = 0;
  // Splits by cause, summed over rounds.
  std::int64_t split_materials = 0, split_manifold = 0, split_interface = 0, split_edges = 0, split_faces = 0,
               split_cycle = 0, split_fidelity = 0, split_balance = 0, split_verification = 0,
               split_size = 0;  // split_size: for the element-size bound (--max-edge)
  int root_level = 0;
  std::array<std::int64_t, 3> root_origin{};  // iso-grid index of the root's first voxel
};

struct SurfaceResult {
  InterfaceMesh<3> surface;        // world coordinates; sides[i][0] < sides[i][1]
  OctreeSummary octree;
  std::vector<std::pair<std::string, double>> seconds;
  // Octree leaves (for inspection): 8 corners each in world coordinates.
  std::vector<Vec<3>> leaf_points;
  std::vector<std::array<std::int32_t, 8>> leaf_cells;
  std::vector<std::int32_t> leaf_level, leaf_materials;
};

Result<SurfaceResult> make_surface(const Image3& image, const SurfaceOptions& options);

// Writes the leaves of `result` as a .vtu of voxels with cell arrays level and materials.
Result<void> write_octree(const SurfaceResult& result, const std::string& path);

}  // namespace hord
