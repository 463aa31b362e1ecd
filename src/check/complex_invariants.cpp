#include "complex_invariants.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>

namespace hord {

std::int64_t ComplexInvariants::total_euler() const {
  std::int64_t s = 0;
  for (auto e : euler) s += e;
  return s;
}

namespace detail {

namespace {
template <int K>
constexpr int kEdges = K == 2 ? 1 : K;  // a segment is itself one edge

template <int K, class Id>
std::array<Id, 2> edge(const std::array<Id, K>& v, int e) {
  Id a, b;
  if constexpr (K == 2) {
    a = v[0], b = v[1];
  } else {
    a = v[e], b = v[(e + 1) % K];  // quads in cyclic order; triangles: all pairs
  }
  return {std::min(a, b), std::max(a, b)};
}
}  // namespace

template <int K, class Id>
std::vector<ComplexInvariants> complex_invariants(std::vector<GroupedCell<K, Id>> cells, std::int32_t num_groups) {
  std::vector<ComplexInvariants> out(static_cast<std::size_t>(num_groups));
  tbb::parallel_sort(cells.begin(), cells.end(), [](const auto& x, const auto& y) { return x.group < y.group; });
  std::vector<std::size_t> start(static_cast<std::size_t>(num_groups) + 1, 0);
  for (const auto& c : cells) ++start[static_cast<std::size_t>(c.group) + 1];
  for (std::size_t g = 0; g < static_cast<std::size_t>(num_groups); ++g) start[g + 1] += start[g];

  tbb::parallel_for(std::int32_t(0), num_groups, [&](std::int32_t g) {
    const std::size_t b = start[static_cast<std::size_t>(g)], e = start[static_cast<std::size_t>(g) + 1];
    if (b == e) return;
    std::vector<Id> verts;
    verts.reserve((e - b) * K);
    for (std::size_t i = b; i < e; ++i)
      for (auto v : cells[i].v) verts.push_back(v);
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    auto id = [&](Id v) {
      return static_cast<std::int32_t>(std::lower_bound(verts.begin(), verts.end(), v) - verts.begin());
    };
    UnionFind uf(verts.size());
    std::vector<std::array<std::int32_t, K>> local(e - b);
    for (std::size_t i = b; i < e; ++i) {
      for (int k = 0; k < K; ++k) local[i - b][k] = id(cells[i].v[k]);
      for (int k = 1; k < K; ++k) uf.unite(local[i - b][0], local[i - b][k]);
    }
    // Compact component ids in order of first vertex: deterministic.
    std::vector<std::int32_t> comp(verts.size(), -1);
    std::int32_t ncomp = 0;
    for (std::size_t v = 0; v < verts.size(); ++v) {
      const auto r = static_cast<std::size_t>(uf.find(static_cast<std::int32_t>(v)));
      if (comp[r] < 0) comp[r] = ncomp++;
      comp[v] = comp[r];
    }
    std::vector<std::int64_t> chi(static_cast<std::size_t>(ncomp), 0);
    for (std::size_t v = 0; v < verts.size(); ++v) ++chi[static_cast<std::size_t>(comp[v])];
    std::vector<std::array<std::int32_t, 2>> edges;  // local vertex ids
    edges.reserve(local.size() * kEdges<K>);
    for (const auto& c : local)
      for (int k = 0; k < kEdges<K>; ++k) edges.push_back(edge<K, std::int32_t>(c, k));
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    for (const auto& ed : edges) --chi[static_cast<std::size_t>(comp[static_cast<std::size_t>(ed[0])])];
    if constexpr (K > 2) {
      // Faces: count distinct ones (a repeated face is one cell of the complex).
      std::vector<std::array<std::int32_t, K>> faces = local;
      for (auto& f : faces) std::sort(f.begin(), f.end());
      std::sort(faces.begin(), faces.end());
      faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
      for (const auto& f : faces) ++chi[static_cast<std::size_t>(comp[static_cast<std::size_t>(f[0])])];
    }
    std::sort(chi.begin(), chi.end());
    out[static_cast<std::size_t>(g)].euler = std::move(chi);
  });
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
