#include "surface/disk_test.hpp"

#include <algorithm>
#include <map>

namespace hord::surface {

namespace {
// Union-find over storage that is reused between calls (the test runs inside
// the decimation's inner loop: no allocation once warmed up).
struct UF {
  std::vector<int>& p;
  UF(std::vector<int>& storage, std::size_t n) : p(storage) {
    p.resize(n);
    for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<int>(i);
  }
  int find(int x) {
    while (p[static_cast<std::size_t>(x)] != x) x = p[static_cast<std::size_t>(x)] = p[static_cast<std::size_t>(p[static_cast<std::size_t>(x)])];
    return x;
  }
  void unite(int a, int b) { p[static_cast<std::size_t>(find(a))] = find(b); }
};
struct Scratch {
  std::vector<std::int64_t> verts;
  std::vector<std::array<int, 4>> q;
  std::vector<std::pair<int, int>> edges;
  std::vector<int> uf, bu, lu, bdeg, nodes;
};
}  // namespace

DiskTest disk_test(const std::vector<std::array<std::int64_t, 4>>& quads, const Rim* rim) {
  DiskTest r;
  if (quads.empty()) {
    r.why = "empty";
    return r;
  }
  thread_local Scratch sc;
  auto& verts = sc.verts;
  verts.clear();
  for (const auto& x : quads) verts.insert(verts.end(), x.begin(), x.end());
  std::sort(verts.begin(), verts.end());
  verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
  auto id = [&](std::int64_t v) { return static_cast<int>(std::lower_bound(verts.begin(), verts.end(), v) - verts.begin()); };
  auto& q = sc.q;
  q.resize(quads.size());
  for (std::size_t i = 0; i < quads.size(); ++i)
    for (int k = 0; k < 4; ++k) q[i][static_cast<std::size_t>(k)] = id(quads[i][static_cast<std::size_t>(k)]);
  // Edges with their degree.
  auto& edges = sc.edges;
  edges.clear();
  UF uf(sc.uf, verts.size());
  for (const auto& x : q)
    for (int k = 0; k < 4; ++k) {
      int a = x[static_cast<std::size_t>(k)], b = x[static_cast<std::size_t>((k + 1) % 4)];
      uf.unite(a, b);
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  const int root = uf.find(0);
  for (std::size_t v = 0; v < verts.size(); ++v)
    if (uf.find(static_cast<int>(v)) != root) {
      r.why = "not connected";
      return r;
    }
  std::sort(edges.begin(), edges.end());
  auto& bdeg = sc.bdeg;
  bdeg.assign(verts.size(), 0);
  UF bu(sc.bu, verts.size());
  std::size_t boundary_edges = 0, distinct_edges = 0;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i + 1;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    const std::size_t d = j - i;
    ++distinct_edges;
    if (d > 2) {
      r.why = "edge in three or more faces";
      return r;
    }
    const auto [ea, eb] = edges[i];
    const bool on = rim && rim->edge(verts[static_cast<std::size_t>(ea)], verts[static_cast<std::size_t>(eb)]);
    if (rim && on != (d == 1)) {
      r.why = d == 1 ? "boundary edge inside the cube" : "interior edge on the cube surface";
      return r;
    }
    if (d == 1) {
      ++bdeg[static_cast<std::size_t>(ea)];
      ++bdeg[static_cast<std::size_t>(eb)];
      bu.unite(ea, eb);
      ++boundary_edges;
    }
    i = j;
  }
  // Manifold at vertices: the link (one segment per incident quad, between the
  // vertex's two neighbours in that quad) is a single path or cycle.
  struct L {
    int v, x, y;
  };
  thread_local std::vector<L> links;
  links.clear();
  for (const auto& x : q)
    for (int k = 0; k < 4; ++k)
      links.push_back({x[static_cast<std::size_t>(k)], x[static_cast<std::size_t>((k + 3) % 4)], x[static_cast<std::size_t>((k + 1) % 4)]});
  std::sort(links.begin(), links.end(), [](const L& a, const L& b) { return a.v < b.v; });
  auto& nodes = sc.nodes;
  for (std::size_t i = 0; i < links.size();) {
    std::size_t j = i + 1;
    while (j < links.size() && links[j].v == links[i].v) ++j;
    nodes.clear();
    for (std::size_t k = i; k < j; ++k) nodes.push_back(links[k].x), nodes.push_back(links[k].y);
    std::sort(nodes.begin(), nodes.end());
    // Degrees in the link graph: multiplicities in the sorted list.
    for (std::size_t k = 0; k < nodes.size();) {
      std::size_t m = k + 1;
      while (m < nodes.size() && nodes[m] == nodes[k]) ++m;
      if (m - k > 2) {
        r.why = "not manifold at a vertex";
        return r;
      }
      k = m;
    }
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    UF lu(sc.lu, nodes.size());
    auto lid = [&](int n) { return static_cast<int>(std::lower_bound(nodes.begin(), nodes.end(), n) - nodes.begin()); };
    for (std::size_t k = i; k < j; ++k) lu.unite(lid(links[k].x), lid(links[k].y));
    for (std::size_t k = 1; k < nodes.size(); ++k)
      if (lu.find(static_cast<int>(k)) != lu.find(0)) {
        r.why = "not manifold at a vertex (pinched)";
        return r;
      }
    i = j;
  }
  if (boundary_edges == 0) {
    r.why = "closed surface";
    return r;
  }
  int bcomp = -1;
  for (std::size_t v = 0; v < verts.size(); ++v) {
    if (bdeg[v] == 0) {
      if (rim && rim->vertex(verts[v])) {
        r.why = "interior vertex on the cube surface";
        return r;
      }
      continue;
    }
    if (bdeg[v] != 2) {
      r.why = "boundary not a simple cycle";
      return r;
    }
    if (bcomp < 0) bcomp = bu.find(static_cast<int>(v));
    else if (bu.find(static_cast<int>(v)) != bcomp) {
      r.why = "several boundary cycles";
      return r;
    }
  }
  const long chi = static_cast<long>(verts.size()) - static_cast<long>(distinct_edges) + static_cast<long>(quads.size());
  if (chi != 1) {
    r.why = "Euler characteristic not 1";
    return r;
  }
  r.disk = true;
  return r;
}

DiskTest arc_test(const std::vector<std::array<std::int64_t, 2>>& segs, const std::function<bool(std::int64_t)>& on_rim) {
  DiskTest r;
  if (segs.empty()) {
    r.why = "empty";
    return r;
  }
  std::map<std::int64_t, int> deg;
  for (const auto& s : segs) ++deg[s[0]], ++deg[s[1]];
  std::vector<std::int64_t> verts;
  for (const auto& [v, d] : deg) verts.push_back(v);
  auto id = [&](std::int64_t v) { return static_cast<int>(std::lower_bound(verts.begin(), verts.end(), v) - verts.begin()); };
  std::vector<int> storage;
  UF uf(storage, verts.size());
  for (const auto& s : segs) uf.unite(id(s[0]), id(s[1]));
  int ends = 0;
  for (const auto& [v, d] : deg) {
    if (uf.find(id(v)) != uf.find(0)) {
      r.why = "not connected";
      return r;
    }
    if (d > 2) {
      r.why = "branching";
      return r;
    }
    if (d == 1) ++ends;
    if (on_rim && (on_rim(v) != (d == 1))) {
      r.why = d == 1 ? "end inside the square" : "interior point on the square's boundary";
      return r;
    }
  }
  if (ends != 2) {
    r.why = "closed curve";
    return r;
  }
  r.disk = true;
  return r;
}

}  // namespace hord::surface
