#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>

#include "hord/mesh_adjacency.hpp"

namespace hord {

template <int D>
VertexCells vertex_cells(std::size_t num_points, const std::vector<std::array<std::int32_t, D + 1>>& cells) {
  VertexCells vc;
  vc.offsets.assign(num_points + 1, 0);
  if (cells.size() < (std::size_t(1) << 15)) {
    for (const auto& c : cells)
      for (auto v : c) ++vc.offsets[static_cast<std::size_t>(v) + 1];
    for (std::size_t i = 0; i < num_points; ++i) vc.offsets[i + 1] += vc.offsets[i];
    vc.cells.resize(static_cast<std::size_t>(vc.offsets[num_points]));
    std::vector<std::int64_t> fill(vc.offsets.begin(), vc.offsets.end() - 1);
    for (std::size_t c = 0; c < cells.size(); ++c)
      for (auto v : cells[c]) vc.cells[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<std::int32_t>(c);
    return vc;
  }
  // Large meshes: counted and filled in parallel with atomic slots, then each
  // vertex's list sorted, which gives the sequential order (ascending cells).
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells.size(), 4096), [&](const auto& r) {
    for (std::size_t c = r.begin(); c != r.end(); ++c)
      for (auto v : cells[c]) __atomic_fetch_add(&vc.offsets[static_cast<std::size_t>(v) + 1], 1, __ATOMIC_RELAXED);
  });
  for (std::size_t i = 0; i < num_points; ++i) vc.offsets[i + 1] += vc.offsets[i];
  vc.cells.resize(static_cast<std::size_t>(vc.offsets[num_points]));
  std::vector<std::int64_t> fill(vc.offsets.begin(), vc.offsets.end() - 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells.size(), 4096), [&](const auto& r) {
    for (std::size_t c = r.begin(); c != r.end(); ++c)
      for (auto v : cells[c]) {
        const std::int64_t at = __atomic_fetch_add(&fill[static_cast<std::size_t>(v)], 1, __ATOMIC_RELAXED);
        vc.cells[static_cast<std::size_t>(at)] = static_cast<std::int32_t>(c);
      }
  });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, num_points, 4096), [&](const auto& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v)
      std::sort(vc.cells.begin() + vc.offsets[v], vc.cells.begin() + vc.offsets[v + 1]);
  });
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
  // Every facet is matched once, at its lowest vertex v: gather the facets of
  // the cells around v whose lowest vertex is v, sort them, and pair equal
  // ones. Each facet slot is written by exactly one v, so this runs in parallel.
  struct Side {
    std::array<std::int32_t, D> key;  // sorted facet vertices
    std::int32_t cell;
    std::int32_t facet;
    bool operator<(const Side& o) const { return key != o.key ? key < o.key : cell < o.cell; }
  };
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, num_points, 1024), [&](const auto& range) {
    std::vector<Side> sides;
    for (std::size_t v = range.begin(); v != range.end(); ++v) {
      sides.clear();
      const auto vi = static_cast<std::int32_t>(v);
      for (std::int64_t i = vc.offsets[v]; i < vc.offsets[v + 1]; ++i) {
        const std::int32_t c = vc.cells[static_cast<std::size_t>(i)];
        const auto& cell = cells[static_cast<std::size_t>(c)];
        if (has_repeated_vertex<D>(cell)) continue;
        for (int f = 0; f <= D; ++f) {
          if (cell[f] == vi) continue;  // the facet opposite v does not contain it
          Side s{{}, c, f};
          int k = 0;
          bool lowest = true;
          for (int j = 0; j <= D; ++j) {
            if (j == f) continue;
            s.key[k++] = cell[j];
            if (cell[j] < vi) lowest = false;
          }
          if (!lowest) continue;
          std::sort(s.key.begin(), s.key.end());
          sides.push_back(s);
        }
      }
      std::sort(sides.begin(), sides.end());
      for (std::size_t b = 0; b < sides.size();) {
        std::size_t e = b + 1;
        while (e < sides.size() && sides[e].key == sides[b].key) ++e;
        if (e - b == 2) {
          nb[static_cast<std::size_t>(sides[b].cell) * (D + 1) + sides[b].facet] = sides[b + 1].cell;
          nb[static_cast<std::size_t>(sides[b + 1].cell) * (D + 1) + sides[b + 1].facet] = sides[b].cell;
        } else if (e - b > 2) {
          for (std::size_t k = b; k < e; ++k)
            nb[static_cast<std::size_t>(sides[k].cell) * (D + 1) + sides[k].facet] = kNonManifold;
        }
        b = e;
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
