#include "pipeline/memory_estimate.hpp"

#include <fmt/format.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "hord/iso_grid.hpp"

namespace hord {

namespace {

// Linear offset of iso cell j along each axis into the native labels.
template <int D>
std::array<std::vector<std::int64_t>, D> axis_offsets(const IsoGrid<D>& g, const LabelImage<D>& image) {
  std::array<std::vector<std::int64_t>, D> off;
  std::int64_t stride = 1;
  for (int a = 0; a < D; ++a) {
    off[a].resize(static_cast<std::size_t>(g.dims[a]));
    for (std::int64_t j = 0; j < g.dims[a]; ++j)
      off[a][static_cast<std::size_t>(j)] = stride * (g.identity ? j : g.map[a][static_cast<std::size_t>(j)]);
    stride *= image.dims[a];
  }
  return off;
}

}  // namespace

template <int D>
MemoryEstimate estimate_mesh_memory(const LabelImage<D>& image, const MeshOptions& options, const MemoryModel& model) {
  MemoryEstimate e;
  const IsoGrid<D> g = make_iso_grid(image);
  const auto off = axis_offsets(g, image);
  const Label* lab = image.labels.data();
  const Label bg = options.background;
  std::vector<char> present(kMaxLabel + 1, 0);
  e.voxels = g.size();
  IVec<D> j{};
  // Axis 0 innermost; the label of a neighbour along axis a is one offset away.
  for (std::int64_t n = 0; n < e.voxels; ++n) {
    std::int64_t base = 0;
    for (int a = 0; a < D; ++a) base += off[a][static_cast<std::size_t>(j[a])];
    const Label l = lab[base];
    present[l] = 1;
    bool boundary = false;
    for (int a = 0; a < D && !boundary; ++a) {
      const auto& o = off[a];
      const std::int64_t here = o[static_cast<std::size_t>(j[a])];
      for (const int s : {-1, 1}) {
        const std::int64_t k = j[a] + s;
        const Label m = (k < 0 || k >= g.dims[a]) ? bg : lab[base - here + o[static_cast<std::size_t>(k)]];
        if (m != l) {
          boundary = true;
          break;
        }
      }
    }
    e.boundary_voxels += boundary;
    for (int a = 0; a < D; ++a) {
      if (++j[a] < g.dims[a]) break;
      j[a] = 0;
    }
  }
  for (const char p : present) e.labels += p;
  // The workers that will run: the arena's, unless a limit (--threads) is lower.
  const std::size_t arena = static_cast<std::size_t>(std::max(1, tbb::this_task_arena::max_concurrency()));
  e.threads = static_cast<std::int64_t>(
      std::max<std::size_t>(1, std::min(arena, tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism))));
  const double b = static_cast<double>(e.boundary_voxels);
  const double others = static_cast<double>(e.threads - 1);
  const double bytes = model.margin * (model.base_bytes + model.per_voxel * static_cast<double>(e.voxels) + model.per_boundary * b +
                                       others * (model.per_voxel_thread * static_cast<double>(e.voxels) + model.per_boundary_thread * b));
  e.bytes = static_cast<std::int64_t>(std::min(bytes, 9.0e18));
  return e;
}

template MemoryEstimate estimate_mesh_memory(const LabelImage<2>&, const MeshOptions&, const MemoryModel&);
template MemoryEstimate estimate_mesh_memory(const LabelImage<3>&, const MeshOptions&, const MemoryModel&);

std::optional<std::int64_t> parse_mem_available(const std::string& meminfo) {
  std::istringstream in(meminfo);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("MemAvailable:", 0) != 0) continue;
    std::istringstream f(line.substr(13));
    std::int64_t kb = -1;
    std::string unit;
    if (!(f >> kb) || kb < 0) return std::nullopt;
    f >> unit;
    if (!unit.empty() && unit != "kB") return std::nullopt;
    return kb * 1024;
  }
  return std::nullopt;
}

std::optional<std::int64_t> available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  if (!in) return std::nullopt;
  std::stringstream s;
  s << in.rdbuf();
  return parse_mem_available(s.str());
}

std::optional<std::string> memory_refusal(const MemoryEstimate& e, std::optional<std::int64_t> available,
                                          std::int64_t current, std::int64_t max_bytes) {
  auto gb = [](double bytes) { return fmt::format("{:.2f} GB", bytes / 1e9); };
  const std::string what =
      fmt::format("meshing needs an estimated {} of memory ({} voxels on the isotropic grid, {} boundary voxels, {} "
                  "labels, {} threads)",
                  gb(static_cast<double>(e.bytes)), e.voxels, e.boundary_voxels, e.labels, e.threads);
  if (max_bytes > 0 && e.bytes > max_bytes)
    return fmt::format("{}, more than --max-memory {}; raise --max-memory, or crop or downsample the image", what,
                       gb(static_cast<double>(max_bytes)));
  if (available && e.bytes - current > *available)
    return fmt::format("{}, more than the {} available on this machine (MemAvailable {} plus {} already held); crop "
                       "or downsample the image, or free memory",
                       what, gb(static_cast<double>(*available + current)), gb(static_cast<double>(*available)),
                       gb(static_cast<double>(current)));
  return std::nullopt;
}

}  // namespace hord
