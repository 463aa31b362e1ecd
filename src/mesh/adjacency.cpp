#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>

#include "hord/mesh_adjacency.hpp"

namespace hord {

template <int D>
VertexCells vertex_cells(std::size_t num_points, const std::vector<std::array<std::int32_t, D + 1>>& cells) {
  VertexCells vc;
  vc.offsets.assign(num_points + 1, 0);
  for (const auto& c : cells)
    for (auto v : c) ++vc.offsets[static_cast<std::size_t>(v) + 1];
  for (std::size_t i = 0; i < num_points; ++i) vc.offsets[i + 1] += vc.offsets[i];
  vc.cells.resize(static_cast<std::size_t>(vc.offsets[num_points]));
  std::vector<std::int64_t> fill(vc.offsets.begin(), vc.offsets.end() - 1);
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (auto v : cells[c]) vc.cells[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<std::int32_t>(c);
  return vc;
}

namespace {
template <int D>
bool has_repeated_vertex(const std::array<std::int32_t, D + 1>& c) {
  for (int i = 0; i <= D; ++i)
    for (int j = i + 1; j <= D; ++j)
      if (c[i] == c[j]) return true;
  return false;
}

template <int D>
bool contains(const std::array<std::int32_t, D + 1>& c, std::int32_t v) {
  return std::find(c.begin(), c.end(), v) != c.end();
}
}  // namespace

template <int D>
std::vector<std::int32_t> facet_neighbors(std::size_t num_points,
                                          const std::vector<std::array<std::int32_t, D + 1>>& cells,
                                          const VertexCells* incidence) {
  VertexCells local;
  if (!incidence) {
    local = vertex_cells<D>(num_points, cells);
    incidence = &local;
  }
  const VertexCells& vc = *incidence;
  std::vector<std::int32_t> nb(cells.size() * (D + 1), kNoNeighbor);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells.size(), 4096), [&](const auto& range) {
    for (std::size_t c = range.begin(); c != range.end(); ++c) {
      const auto& cell = cells[c];
      if (has_repeated_vertex<D>(cell)) continue;
      for (int f = 0; f <= D; ++f) {
        // The facet's vertex of lowest degree bounds the search.
        std::int32_t pivot = -1;
        std::int64_t best = -1;
        for (int k = 0; k <= D; ++k) {
          if (k == f) continue;
          const auto v = static_cast<std::size_t>(cell[k]);
          const std::int64_t deg = vc.offsets[v + 1] - vc.offsets[v];
          if (pivot < 0 || deg < best) pivot = cell[k], best = deg;
        }
        std::int32_t found = kNoNeighbor;
        const auto p = static_cast<std::size_t>(pivot);
        for (std::int64_t i = vc.offsets[p]; i < vc.offsets[p + 1]; ++i) {
          const std::int32_t o = vc.cells[static_cast<std::size_t>(i)];
          if (static_cast<std::size_t>(o) == c) continue;
          const auto& other = cells[static_cast<std::size_t>(o)];
          bool all = true;
          for (int k = 0; k <= D && all; ++k)
            if (k != f && !contains<D>(other, cell[k])) all = false;
          if (!all || has_repeated_vertex<D>(other)) continue;
          if (found == kNoNeighbor) {
            found = o;
          } else if (found != o) {
            found = kNonManifold;
            break;
          }
        }
        nb[c * (D + 1) + f] = found;
      }
    }
  });
  return nb;
}

template VertexCells vertex_cells<2>(std::size_t, const std::vector<std::array<std::int32_t, 3>>&);
template VertexCells vertex_cells<3>(std::size_t, const std::vector<std::array<std::int32_t, 4>>&);
template std::vector<std::int32_t> facet_neighbors<2>(std::size_t, const std::vector<std::array<std::int32_t, 3>>&,
                                                      const VertexCells*);
template std::vector<std::int32_t> facet_neighbors<3>(std::size_t, const std::vector<std::array<std::int32_t, 4>>&,
                                                      const VertexCells*);

}  // namespace hord
