// Peak memory of `hord mesh`, estimated from the image before refinement, so
// that an image too large for the machine is refused with a clear message
// (exit 2) instead of being killed by the kernel's out-of-memory killer.
//
// The model is linear in numbers computed from the image on the isotropic
// grid the mesher works on (iso_grid.hpp):
//   N  cells of that grid ("voxels"),
//   B  boundary cells: cells with a face neighbour of another label, or on the
//      grid's border with a label other than the background,
//   T  worker threads (the --threads limit, else every core),
// and gives the peak of the whole process (image, tree, fill, decimation,
// verification):
//   peak bytes = margin · (base + per_voxel · N + per_boundary · B
//                          + (T - 1) · (per_voxel_thread · N + per_boundary_thread · B))
// (each worker beyond the first holds its own scratch and heap arena, whose
// freed memory stays resident: liver, 55 M cells, took 26 to 76 MB more with
// two threads than with one).
// The labels L are counted and reported too; the measurements needed no term
// of their own (materials cost through their boundary cells).
//
// Calibration (docs/fuzzing.md has the table): `hord mesh --report` on
// phantoms and on aal, aal halved, liver and aal upsampled 2x (3D; 33 K to
// 57 M voxels), with the peak RSS it measures (peak_rss_kb) and this
// estimate's inputs; the constants are the tightest upper bound of the
// measured peaks (scripts/calibrate_memory.sh solves for it and prints the
// table), rounded up, and the margin covers the spread. The thread term
// comes from runs with --threads 1 and 2 (see the constants). When the
// pipeline's memory use changes, re-run scripts/calibrate_memory.sh (and
// --2d) and edit kMemoryModel3D / kMemoryModel2D.
#pragma once
#include <cstdint>
#include <optional>
#include <string>

#include "hord/image.hpp"
#include "hord/mesher.hpp"

namespace hord {

struct MemoryModel {
  double base_bytes;    // process baseline (libraries, thread pools)
  double per_voxel;     // bytes per iso-grid cell
  double per_boundary;  // bytes per boundary cell
  double margin;        // multiplies the sum (spread of the measurements)
  double per_voxel_thread;     // bytes per iso-grid cell for each worker thread beyond the first
  double per_boundary_thread;  // bytes per boundary cell for each
};

// Fitted 2026-12-24 on this project's Debian 12 machine (Release build), at
// f2b047a's memory use (docs/fuzzing.md). The 3D thread term is above the
// script's fit (48 B): one liver pair measured under taskset gave 126 B.
inline constexpr MemoryModel kMemoryModel3D{92e6, 9.6, 770.0, 1.2, 0.0, 130.0};
inline constexpr MemoryModel kMemoryModel2D{30e6, 7.8, 1140.0, 1.2, 1.0, 0.0};

struct MemoryEstimate {
  std::int64_t voxels = 0;           // N
  std::int64_t boundary_voxels = 0;  // B
  std::int64_t labels = 0;           // L
  std::int64_t threads = 1;          // T
  std::int64_t bytes = 0;            // estimated peak of the whole process
};

// Counts N, B and L (one pass over the iso grid) and applies the model, with
// T the workers that will run: the task arena's, or a lower limit
// (tbb::global_control, e.g. --threads).
template <int D>
MemoryEstimate estimate_mesh_memory(const LabelImage<D>& image, const MeshOptions& options,
                                    const MemoryModel& model = D == 3 ? kMemoryModel3D : kMemoryModel2D);

// MemAvailable of /proc/meminfo in bytes (nullopt when unknown), and its parser.
std::optional<std::int64_t> available_memory_bytes();
std::optional<std::int64_t> parse_mem_available(const std::string& meminfo);

// Why meshing must not start, or nullopt when it may. `available` is the
// memory the system can still give (MemAvailable) and `current` what this
// process already holds (the image), which counts in the estimate;
// `max_bytes` a user limit (--max-memory), 0 for none.
std::optional<std::string> memory_refusal(const MemoryEstimate& e, std::optional<std::int64_t> available,
                                          std::int64_t current, std::int64_t max_bytes);

}  // namespace hord
