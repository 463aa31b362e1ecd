// HORD §3.3: decimation by half-edge collapse a -> b (coordinates stay on the
// lattice, every predicate stays exact). A collapse is accepted only if
//  1. quality: no new tetrahedron is inverted, degenerate, or has a dihedral
//     angle below the bound;
//  2. fidelity, per material L: every moved boundary triangle of L stays within
//     h(M,I) of L's voxel faces, and every voxel face of L whose witnesses (the
//     triangles certifying it within h(I,M)) were destroyed is certified again
//     by the remaining and the new triangles;
//  3. topology: a boundary vertex moves only inside its stratum (an A|B vertex
//     along an A|B edge, a junction vertex along its junction curve, corners of
//     four or more materials never), the link condition holds on the
//     tetrahedral complex and on every interface complex and junction curve
//     through the edge, and the image's stratum inside the union of the two
//     vertices' octree leaves is one disk (one arc for a junction curve).
//  4. size (with --max-edge): no new edge is longer than the bound.
// Shortest edges first, repeated until no collapse is accepted; in parallel
// over blocks of space, with a result that does not depend on the thread
// count (decimate.cpp).
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "check/boundary_elements.hpp"
#include "check/fidelity_reference.hpp"
#include "fill/fill.hpp"
#include "octree/rooted_grid.hpp"

namespace hord::decimate {

struct Options {
  double angle = 15.0;            // degrees
  double h_im = 1.0, h_mi = 1.0;  // iso voxels
  Label background = 0;
  bool single_manifold = true;    // the leaf-union condition (the paper's)
  std::int32_t block_voxels = 32; // edge of the parallel blocks (a power of two >= 8); the result depends on it, not on threads
  std::optional<double> max_edge; // iso voxels: no collapse creates a longer edge (--max-edge)
  bool skip_repeats = true;       // an edge popped twice in a row is tried once (the same mesh either way)
  bool skip_quiet_blocks = true;  // a block where nothing changed since its edges were tried is passed over (the same mesh either way)
  bool check_quiet_blocks = false;  // for the test: visit the quiet blocks all the same, counting those that did anything
  std::function<void(double)> progress;
};

struct Stats {
  std::int64_t attempts = 0, accepted = 0, deferred = 0;  // deferred: reached outside its block, tried again later
  std::int64_t rejected_stratum = 0, rejected_link = 0, rejected_quality = 0, rejected_mesh_to_image = 0,
               rejected_image_to_mesh = 0, rejected_manifold = 0, rejected_embedding = 0, rejected_edge_length = 0;
  std::int64_t repeats_skipped = 0;  // edges popped again right after themselves (queued twice), not tried again
  std::int64_t blocks_visited = 0, blocks_quiet = 0;  // blocks processed, and passed over as quiet (quiet_blocks.hpp)
  std::int64_t quiet_misjudged = 0;  // with check_quiet_blocks: quiet blocks that pushed an edge or deferred a vertex
  int passes = 0;
  std::vector<std::int64_t> attempts_per_pass;  // attempts (deferred ones too) in each pass
  // Where the time went (the cost model of docs/design.md): setup steps, the
  // collapse loop, and within it the attempts by outcome ("accepted",
  // "rejected_quality", ...), and the time in each step of every attempt that reached it (thread time: summed over threads).
  std::vector<std::pair<std::string, double>> seconds, seconds_by_outcome, seconds_by_step;
  std::int64_t bytes = 0;  // held by the decimation's structures at the end of setup
};

struct Input {
  const IsoGrid<3>* grid = nullptr;
  const octree::RootedGrid<3>* rooted = nullptr;
  const octree::LinearTree<3>* tree = nullptr;
  const detail::FidelityReference<3>* ref = nullptr;  // the voxel faces fidelity refers to (native)
};

// Decimates `mesh` in place (compacted on return).
Stats decimate(fill::LatticeTets& mesh, const Input& input, const Options& options);

}  // namespace hord::decimate
