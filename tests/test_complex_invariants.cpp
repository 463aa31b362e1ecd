// complex_invariants against a plain count: the distinct vertices, edges and
// faces of each group's complex in sets, its components by a search over
// vertices joined by edges. Random complexes of segments, triangles and quads
// over few vertices, so that cells share vertices and edges, repeat, pinch at
// a vertex and (as a mesh's bad input may) repeat a vertex inside a cell.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include "check/complex_invariants.hpp"

using namespace hord;
using namespace hord::detail;

namespace {

template <int K>
std::vector<std::array<std::int64_t, 2>> edges_of(const std::array<std::int64_t, K>& v) {
  std::vector<std::array<std::int64_t, 2>> e;
  const int n = K == 2 ? 1 : K;  // quads and triangles: cyclic; a segment is one edge
  for (int k = 0; k < n; ++k) {
    const std::int64_t a = v[static_cast<std::size_t>(k)], b = v[static_cast<std::size_t>((k + 1) % K)];
    e.push_back({std::min(a, b), std::max(a, b)});
  }
  return e;
}

template <int K>
std::vector<ComplexInvariants> plain(const std::vector<GroupedCell<K>>& cells, std::int32_t ng) {
  std::vector<ComplexInvariants> out(static_cast<std::size_t>(ng));
  for (std::int32_t g = 0; g < ng; ++g) {
    std::set<std::int64_t> verts;
    std::set<std::array<std::int64_t, 2>> edges;
    std::set<std::array<std::int64_t, K>> faces;
    for (const auto& c : cells) {
      if (c.group != g) continue;
      for (auto x : c.v) verts.insert(x);
      for (const auto& e : edges_of<K>(c.v)) edges.insert(e);
      auto f = c.v;
      std::sort(f.begin(), f.end());
      faces.insert(f);
    }
    if (verts.empty()) continue;
    std::map<std::int64_t, std::set<std::int64_t>> adj;
    for (const auto& e : edges) adj[e[0]].insert(e[1]), adj[e[1]].insert(e[0]);
    std::map<std::int64_t, int> comp;
    int nc = 0;
    for (auto v : verts) {
      if (comp.count(v)) continue;
      std::vector<std::int64_t> stack{v};
      comp[v] = nc;
      while (!stack.empty()) {
        const auto x = stack.back();
        stack.pop_back();
        for (auto y : adj[x])
          if (!comp.count(y)) comp[y] = nc, stack.push_back(y);
      }
      ++nc;
    }
    std::vector<std::int64_t> chi(static_cast<std::size_t>(nc), 0);
    for (auto v : verts) ++chi[static_cast<std::size_t>(comp[v])];
    for (const auto& e : edges) --chi[static_cast<std::size_t>(comp[e[0]])];
    if constexpr (K > 2)
      for (const auto& f : faces) ++chi[static_cast<std::size_t>(comp[f[0]])];
    std::sort(chi.begin(), chi.end());
    out[static_cast<std::size_t>(g)].euler = chi;
  }
  return out;
}

// The same cells with 32-bit vertex ids.
template <int K>
std::vector<GroupedCell<K, std::int32_t>> narrow_ids(const std::vector<GroupedCell<K>>& cells) {
  std::vector<GroupedCell<K, std::int32_t>> out;
  for (const auto& c : cells) {
    GroupedCell<K, std::int32_t> n{c.group, {}};
    for (int k = 0; k < K; ++k) n.v[static_cast<std::size_t>(k)] = static_cast<std::int32_t>(c.v[static_cast<std::size_t>(k)]);
    out.push_back(n);
  }
  return out;
}

template <int K>
void random_complexes(std::uint32_t seed, int trials) {
  std::mt19937 rng(seed);
  int repeated = 0, degenerate = 0, several = 0;
  for (int t = 0; t < trials; ++t) {
    const int nv = 3 + static_cast<int>(rng() % 30), ng = 1 + static_cast<int>(rng() % 4);
    const int ncells = static_cast<int>(rng() % 40);
    std::vector<GroupedCell<K>> cells;
    for (int i = 0; i < ncells; ++i) {
      GroupedCell<K> c{static_cast<std::int32_t>(rng() % static_cast<unsigned>(ng)), {}};
      for (auto& x : c.v) x = 1000 + 7 * static_cast<std::int64_t>(rng() % static_cast<unsigned>(nv));  // ids need not be dense
      const bool deg = std::set<std::int64_t>(c.v.begin(), c.v.end()).size() < K;
      degenerate += deg;
      cells.push_back(c);
      if (rng() % 8 == 0) {  // the same cell again, its vertices rotated
        std::rotate(c.v.begin(), c.v.begin() + 1, c.v.end());
        cells.push_back(c);
        ++repeated;
      }
    }
    const auto want = plain<K>(cells, ng);
    for (const auto& w : want) several += w.components() > 1;
    ASSERT_EQ(complex_invariants<K>(cells, ng), want) << "K " << K << " trial " << t;
    // 32-bit ids give the same.
    ASSERT_EQ((complex_invariants<K, std::int32_t>(narrow_ids<K>(cells), ng)), want) << "K " << K << " trial " << t;
  }
  EXPECT_GT(repeated, trials / 4);
  EXPECT_GT(degenerate, 10);
  EXPECT_GT(several, trials / 4);
}

// Large groups (over 2^16 corners: complex_invariants sorts them by a radix
// sort) with ids spread beyond 2^16 (two digits), against the same count.
template <int K>
void large_complexes(std::uint32_t seed) {
  std::mt19937 rng(seed);
  for (const std::int64_t spread : {std::int64_t(40000), std::int64_t(3000000000)}) {
    const int ng = 2, ncells = 60000;  // more than 2^16 corners per group
    std::vector<GroupedCell<K>> cells;
    for (int i = 0; i < ncells; ++i) {
      GroupedCell<K> c{static_cast<std::int32_t>(rng() % 2), {}};
      const std::int64_t base = static_cast<std::int64_t>(rng() % 12000);
      for (auto& x : c.v) x = (base + static_cast<std::int64_t>(rng() % 6)) * (spread / 12000);  // neighbours share vertices
      cells.push_back(c);
    }
    const auto want = plain<K>(cells, ng);
    ASSERT_EQ(complex_invariants<K>(cells, ng), want) << "K " << K << " spread " << spread;
    if (spread < (std::int64_t(1) << 31)) {
      ASSERT_EQ((complex_invariants<K, std::int32_t>(narrow_ids<K>(cells), ng)), want) << "K " << K << " spread " << spread;
    }
    int multi = 0;
    for (const auto& w : want) multi += w.components() > 1;
    EXPECT_GT(multi, 0);
  }
}

}  // namespace

TEST(ComplexInvariants, LargeGroupsCountLikeSets) {
  large_complexes<3>(4);
  large_complexes<4>(5);
}

TEST(ComplexInvariants, RandomSegmentComplexesCountLikeSets) { random_complexes<2>(1, 3000); }
TEST(ComplexInvariants, RandomTriangleComplexesCountLikeSets) { random_complexes<3>(2, 3000); }
TEST(ComplexInvariants, RandomQuadComplexesCountLikeSets) { random_complexes<4>(3, 3000); }

// Known shapes: a closed quad torus (χ 0), a sphere of triangles (χ 2), two
// squares pinched at a corner (one component, χ 1), a hexagon of segments (χ 0).
TEST(ComplexInvariants, KnownShapes) {
  {
    const int n = 4;  // torus: an n×n quad grid with opposite sides identified
    std::vector<GroupedCell<4>> q;
    auto id = [&](int u, int v) { return static_cast<std::int64_t>((u % n) + n * (v % n)); };
    for (int v = 0; v < n; ++v)
      for (int u = 0; u < n; ++u) q.push_back({0, {id(u, v), id(u + 1, v), id(u + 1, v + 1), id(u, v + 1)}});
    EXPECT_EQ(complex_invariants<4>(q, 1)[0].euler, std::vector<std::int64_t>{0});
  }
  {
    std::vector<GroupedCell<3>> t = {{0, {0, 1, 2}}, {0, {0, 1, 3}}, {0, {0, 2, 3}}, {0, {1, 2, 3}}};
    EXPECT_EQ(complex_invariants<3>(t, 1)[0].euler, std::vector<std::int64_t>{2});
  }
  {
    std::vector<GroupedCell<4>> q = {{0, {0, 1, 4, 3}}, {0, {4, 5, 8, 7}}};
    EXPECT_EQ(complex_invariants<4>(q, 1)[0].euler, std::vector<std::int64_t>{1});
  }
  {
    std::vector<GroupedCell<2>> s;
    for (int k = 0; k < 6; ++k) s.push_back({1, {k, (k + 1) % 6}});
    const auto r = complex_invariants<2>(s, 2);
    EXPECT_TRUE(r[0].euler.empty());
    EXPECT_EQ(r[1].euler, std::vector<std::int64_t>{0});
  }
}
