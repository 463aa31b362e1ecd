#include "complex_invariants.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace hord {

std::int64_t ComplexInvariants::total_euler() const {
  std::int64_t s = 0;
  for (auto e : euler) s += e;
  return s;
}

namespace detail {

namespace {
// Corners joined to corner k of a cell by one of its edges: quads in cyclic
// order (the previous and the next corner), triangles (the other two), a
// segment (the other end).
template <int K>
constexpr int kNeighbours = K == 4 ? 2 : K - 1;
template <int K>
constexpr int neighbour(int k, int j) {
  if constexpr (K == 4) return j == 0 ? (k + 1) % 4 : (k + 3) % 4;
  return (k + 1 + j) % K;
}

// The invariants of one group's cells, counted vertex by vertex: the cells'
// corners sorted by vertex give each vertex its run of incident cells. The
// cells of a run are connected (they share the vertex); a run adds one
// vertex, half its distinct edges (each edge is seen from both ends; a loop
// (v, v) twice from v) and the distinct cells whose least vertex it is.
template <int K, class Id>
std::vector<std::int64_t> group_euler(const std::vector<GroupedCell<K, Id>>& all, const std::size_t* order, std::size_t n) {
  auto cell_vertices = [&](std::size_t i) -> const std::array<Id, K>& { return all[order[i]].v; };
  struct Corner {
    Id v;
    std::uint32_t slot;  // cell * K + corner
    bool operator<(const Corner& o) const { return v < o.v || (v == o.v && slot < o.slot); }
  };
  if (n * K > std::numeric_limits<std::uint32_t>::max()) throw std::length_error("complex_invariants: too many cells in one group");
  std::vector<Corner> corners(n * K);
  bool narrow = true;  // every vertex id in [0, 2^32)
  std::uint64_t max_v = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < K; ++k) {
      const std::size_t slot = i * K + static_cast<std::size_t>(k);
      const Id v = cell_vertices(i)[static_cast<std::size_t>(k)];
      corners[slot] = {v, static_cast<std::uint32_t>(slot)};
      narrow = narrow && v >= 0 && static_cast<std::uint64_t>(v) <= 0xffffffffu;
      if (v > 0) max_v = std::max(max_v, static_cast<std::uint64_t>(v));
    }
  // By (vertex, slot). The corners are in slot order, so a stable sort by
  // vertex alone gives that order: for large groups a radix sort of 16-bit
  // digits (the image's interfaces on aal upsampled 2x: complex_invariants
  // 0.70 -> 0.44-0.53 s), else the comparison sort.
  if (narrow && corners.size() >= (std::size_t(1) << 16)) {
    std::vector<Corner> tmp(corners.size());
    std::vector<std::uint32_t> count(std::size_t(1) << 16);
    for (int shift = 0; shift < 32 && (max_v >> shift) != 0; shift += 16) {
      auto digit = [shift](const Corner& c) { return static_cast<std::size_t>((static_cast<std::uint64_t>(c.v) >> shift) & 0xffffu); };
      std::fill(count.begin(), count.end(), 0u);
      for (const auto& c : corners) ++count[digit(c)];
      std::uint32_t at = 0;
      for (auto& x : count) {
        const std::uint32_t here = x;
        x = at;
        at += here;
      }
      for (const auto& c : corners) tmp[count[digit(c)]++] = c;
      corners.swap(tmp);
    }
  } else {
    std::sort(corners.begin(), corners.end());
  }
  UnionFind uf(n);
  for (std::size_t i = 0; i < corners.size();) {
    std::size_t j = i + 1;
    for (; j < corners.size() && corners[j].v == corners[i].v; ++j)
      uf.unite(static_cast<std::int32_t>(corners[i].slot / K), static_cast<std::int32_t>(corners[j].slot / K));
    i = j;
  }
  // Compact component ids in cell order.
  std::vector<std::int32_t> comp(n, -1);
  std::int32_t ncomp = 0;
  for (std::size_t c = 0; c < n; ++c) {
    const auto r = static_cast<std::size_t>(uf.find(static_cast<std::int32_t>(c)));
    if (comp[r] < 0) comp[r] = ncomp++;
    comp[c] = comp[r];
  }
  std::vector<std::int64_t> chi(static_cast<std::size_t>(ncomp), 0), two_edges(static_cast<std::size_t>(ncomp), 0);
  std::vector<Id> nb;
  std::vector<std::array<Id, K>> least;  // cells whose least vertex is this one, vertices sorted
  for (std::size_t i = 0; i < corners.size();) {
    const Id v = corners[i].v;
    const auto c = static_cast<std::size_t>(comp[corners[i].slot / K]);
    nb.clear(), least.clear();
    bool loop = false;
    std::size_t j = i;
    for (; j < corners.size() && corners[j].v == v; ++j) {
      const std::size_t cell = corners[j].slot / K;
      const int k = static_cast<int>(corners[j].slot % K);
      const auto& cv = cell_vertices(cell);
      for (int q = 0; q < kNeighbours<K>; ++q) {
        const Id u = cv[static_cast<std::size_t>(neighbour<K>(k, q))];
        if (u == v)
          loop = true;
        else
          nb.push_back(u);
      }
      if constexpr (K > 2) {
        // A cell is counted at its least vertex (a repeated cell, or a
        // repeated least vertex, once: the list is made unique).
        if (*std::min_element(cv.begin(), cv.end()) == v) {
          auto sorted = cv;
          std::sort(sorted.begin(), sorted.end());
          least.push_back(sorted);
        }
      }
    }
    i = j;
    std::sort(nb.begin(), nb.end());
    const auto distinct = static_cast<std::int64_t>(std::unique(nb.begin(), nb.end()) - nb.begin());
    chi[c] += 1;
    two_edges[c] += distinct + (loop ? 2 : 0);
    if constexpr (K > 2) {
      std::sort(least.begin(), least.end());
      chi[c] += static_cast<std::int64_t>(std::unique(least.begin(), least.end()) - least.begin());
    }
  }
  for (std::size_t c = 0; c < chi.size(); ++c) chi[c] -= two_edges[c] / 2;
  std::sort(chi.begin(), chi.end());
  return chi;
}
}  // namespace

template <int K, class Id>
std::vector<ComplexInvariants> complex_invariants(std::vector<GroupedCell<K, Id>> cells, std::int32_t num_groups) {
  std::vector<ComplexInvariants> out(static_cast<std::size_t>(num_groups));
  // Cells grouped by a counting sort of their indices (linear; the cells stay).
  std::vector<std::size_t> start(static_cast<std::size_t>(num_groups) + 1, 0);
  for (const auto& c : cells) ++start[static_cast<std::size_t>(c.group) + 1];
  for (std::size_t g = 0; g < static_cast<std::size_t>(num_groups); ++g) start[g + 1] += start[g];
  std::vector<std::size_t> order(cells.size());
  {
    std::vector<std::size_t> at(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < cells.size(); ++i) order[at[static_cast<std::size_t>(cells[i].group)]++] = i;
  }
  auto group = [&](std::int32_t g) {
    const std::size_t b = start[static_cast<std::size_t>(g)], e = start[static_cast<std::size_t>(g) + 1];
    if (b == e) return;
    out[static_cast<std::size_t>(g)].euler = group_euler<K, Id>(cells, order.data() + b, e - b);
  };
  // Small complexes (a leaf's, a face's: the refinement asks for hundreds of
  // thousands) on the calling thread: tasks cost more than they save there.
  // Large ones in parallel, isolated: a thread waiting for them must not take
  // up other work of an enclosing parallel loop, whose per-thread scratch it
  // would overwrite mid-use.
  if (cells.size() < 4096) {
    for (std::int32_t g = 0; g < num_groups; ++g) group(g);
  } else {
    tbb::this_task_arena::isolate([&] { tbb::parallel_for(std::int32_t(0), num_groups, group); });
  }
  return out;
}

template std::vector<ComplexInvariants> complex_invariants<2>(std::vector<GroupedCell<2>>, std::int32_t);
template std::vector<ComplexInvariants> complex_invariants<3>(std::vector<GroupedCell<3>>, std::int32_t);
template std::vector<ComplexInvariants> complex_invariants<4>(std::vector<GroupedCell<4>>, std::int32_t);
template std::vector<ComplexInvariants> complex_invariants<2, std::int32_t>(std::vector<GroupedCell<2, std::int32_t>>, std::int32_t);
template std::vector<ComplexInvariants> complex_invariants<3, std::int32_t>(std::vector<GroupedCell<3, std::int32_t>>, std::int32_t);
template std::vector<ComplexInvariants> complex_invariants<4, std::int32_t>(std::vector<GroupedCell<4, std::int32_t>>, std::int32_t);

}  // namespace detail
}  // namespace hord
