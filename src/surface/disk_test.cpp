#include "surface/disk_test.hpp"

#include <algorithm>
#include <map>

namespace hord::surface {

namespace {
struct UF {
  std::vector<int> p;
  explicit UF(std::size_t n) : p(n) {
    for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<int>(i);
  }
  int find(int x) {
    while (p[static_cast<std::size_t>(x)] != x) x = p[static_cast<std::size_t>(x)] = p[static_cast<std::size_t>(p[static_cast<std::size_t>(x)])];
    return x;
  }
  void unite(int a, int b) { p[static_cast<std::size_t>(find(a))] = find(b); }
};
}  // namespace

DiskTest disk_test(const std::vector<std::array<std::int64_t, 4>>& quads, const Rim* rim) {
  DiskTest r;
  if (quads.empty()) {
    r.why = "empty";
    return r;
  }
  std::vector<std::int64_t> verts;
  for (const auto& q : quads) verts.insert(verts.end(), q.begin(), q.end());
  std::sort(verts.begin(), verts.end());
  verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
  auto id = [&](std::int64_t v) { return static_cast<int>(std::lower_bound(verts.begin(), verts.end(), v) - verts.begin()); };
  // Edges with their degree.
  std::map<std::pair<int, int>, int> deg;
  UF uf(verts.size());
  for (const auto& q : quads)
    for (int k = 0; k < 4; ++k) {
      int a = id(q[k]), b = id(q[(k + 1) % 4]);
      uf.unite(a, b);
      if (a > b) std::swap(a, b);
      ++deg[{a, b}];
    }
  const int root = uf.find(0);
  for (std::size_t v = 0; v < verts.size(); ++v)
    if (uf.find(static_cast<int>(v)) != root) {
      r.why = "not connected";
      return r;
    }
  std::vector<int> bdeg(verts.size(), 0);
  UF bu(verts.size());
  std::size_t boundary_edges = 0;
  for (const auto& [e, d] : deg) {
    if (d > 2) {
      r.why = "edge in three or more faces";
      return r;
    }
    const bool on = rim && rim->edge(verts[static_cast<std::size_t>(e.first)], verts[static_cast<std::size_t>(e.second)]);
    if (rim && on != (d == 1)) {
      r.why = d == 1 ? "boundary edge inside the cube" : "interior edge on the cube surface";
      return r;
    }
    if (d == 1) {
      ++bdeg[static_cast<std::size_t>(e.first)];
      ++bdeg[static_cast<std::size_t>(e.second)];
      bu.unite(e.first, e.second);
      ++boundary_edges;
    }
  }
  // Manifold at vertices: the link (one segment per incident quad, between the
  // vertex's two neighbours in that quad) is a single path or cycle.
  std::vector<std::vector<std::pair<int, int>>> link(verts.size());
  for (const auto& q : quads)
    for (int k = 0; k < 4; ++k) link[static_cast<std::size_t>(id(q[k]))].push_back({id(q[(k + 3) % 4]), id(q[(k + 1) % 4])});
  for (std::size_t v = 0; v < verts.size(); ++v) {
    const auto& L = link[v];
    std::map<int, int> ldeg;
    std::map<int, int> comp;
    for (const auto& [a, b] : L) ++ldeg[a], ++ldeg[b];
    std::vector<int> nodes;
    for (const auto& [n, d] : ldeg) {
      if (d > 2) {
        r.why = "not manifold at a vertex";
        return r;
      }
      nodes.push_back(n);
    }
    UF lu(nodes.size());
    auto lid = [&](int n) { return static_cast<int>(std::lower_bound(nodes.begin(), nodes.end(), n) - nodes.begin()); };
    for (const auto& [a, b] : L) lu.unite(lid(a), lid(b));
    for (std::size_t i = 1; i < nodes.size(); ++i)
      if (lu.find(static_cast<int>(i)) != lu.find(0)) {
        r.why = "not manifold at a vertex (pinched)";
        return r;
      }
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
  const long chi = static_cast<long>(verts.size()) - static_cast<long>(deg.size()) + static_cast<long>(quads.size());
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
  UF uf(verts.size());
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
