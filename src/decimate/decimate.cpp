#include "decimate/decimate.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <numbers>
#include <queue>
#include <unordered_map>

#include "check/distance_engine.hpp"
#include "decimate/compact.hpp"
#include "decimate/vertex_lists.hpp"
#include "check/validity.hpp"
#include "geometry/intersect.hpp"
#include "geometry/predicates.hpp"
#include "hord/error.hpp"
#include "surface/disk_test.hpp"
#include "hord/topology.hpp"
#include <cstdio>
#include <cstdlib>
#include <unordered_set>

namespace hord::decimate {

namespace {

using Pool = VertexLists;
using L3 = octree::Lattice<3>;
using geom::i128;
constexpr std::int32_t kOutside = -1;  // the unmeshed outside, as a material of the strata
constexpr std::int32_t kOmega = -2;    // the dummy vertex coned over a complex's boundary

struct TriKey {
  std::int32_t a, b, c;
  bool operator==(const TriKey&) const = default;
};
struct TriKeyHash {
  std::size_t operator()(const TriKey& k) const {
    std::uint64_t h = static_cast<std::uint32_t>(k.a);
    h = h * 0x9E3779B97F4A7C15ULL ^ static_cast<std::uint32_t>(k.b);
    h = h * 0x9E3779B97F4A7C15ULL ^ static_cast<std::uint32_t>(k.c);
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};
TriKey tri_key(std::int32_t x, std::int32_t y, std::int32_t z) {
  if (x > y) std::swap(x, y);
  if (y > z) std::swap(y, z);
  if (x > y) std::swap(x, y);
  return {x, y, z};
}

geom::I3 i3(const L3& p) { return {p[0], p[1], p[2]}; }

// Orientation on small lattice differences (< 2^13: the determinant < 2^42), exact in int64.
std::int64_t orient64(const std::array<L3, 4>& p) {
  const std::int64_t ux = p[1][0] - p[0][0], uy = p[1][1] - p[0][1], uz = p[1][2] - p[0][2];
  const std::int64_t vx = p[2][0] - p[0][0], vy = p[2][1] - p[0][1], vz = p[2][2] - p[0][2];
  const std::int64_t wx = p[3][0] - p[0][0], wy = p[3][1] - p[0][1], wz = p[3][2] - p[0][2];
  return ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
}

// The two vertices of tetrahedron c (holding a and b) off the edge ab.
std::array<std::int32_t, 2> off_edge(const std::array<std::int32_t, 4>& c, std::int32_t a, std::int32_t b) {
  std::array<std::int32_t, 2> o{};
  int k = 0;
  for (auto w : c)
    if (w != a && w != b) o[static_cast<std::size_t>(k++)] = w;
  return o;
}

// ------------------------------------------------------------------ the mesh

struct State {
  std::vector<L3> pts;
  std::vector<Vec<3>> u;  // u-space
  std::vector<std::array<std::int32_t, 4>> tets;
  std::vector<std::int32_t> lab;
  std::vector<char> alive;
  Pool inc;
};

// A face around vertex v: the other two vertices and the labels on its sides.
struct Face {
  std::int32_t x, y;
  std::int32_t l0, l1;  // l1 = kOutside for a boundary face
  std::int32_t t0;      // a tet holding it
};

void tets_of(const State& s, std::int32_t v, std::vector<std::int32_t>& out) {
  out.clear();
  for (const std::int32_t* p = s.inc.begin(static_cast<std::size_t>(v)); p != s.inc.end(static_cast<std::size_t>(v)); ++p)
    if (s.alive[static_cast<std::size_t>(*p)]) out.push_back(*p);
}

// The faces containing v, each once, from its incident tets.
void faces_of(const State& s, std::int32_t v, const std::vector<std::int32_t>& tv, std::vector<Face>& out) {
  struct F {
    std::int32_t x, y, t;
  };
  std::vector<F> fs;
  fs.reserve(tv.size() * 3);
  for (auto t : tv) {
    const auto& c = s.tets[static_cast<std::size_t>(t)];
    std::int32_t o[3];
    int k = 0;
    for (auto w : c)
      if (w != v) o[k++] = w;
    const std::pair<int, int> pr[3] = {{0, 1}, {0, 2}, {1, 2}};
    for (const auto& [i, j] : pr) fs.push_back({std::min(o[i], o[j]), std::max(o[i], o[j]), t});
  }
  std::sort(fs.begin(), fs.end(), [](const F& p, const F& q) { return std::tie(p.x, p.y, p.t) < std::tie(q.x, q.y, q.t); });
  out.clear();
  for (std::size_t i = 0; i < fs.size();) {
    std::size_t j = i + 1;
    while (j < fs.size() && fs[j].x == fs[i].x && fs[j].y == fs[i].y) ++j;
    const std::int32_t l0 = s.lab[static_cast<std::size_t>(fs[i].t)];
    const std::int32_t l1 = j - i >= 2 ? s.lab[static_cast<std::size_t>(fs[i + 1].t)] : kOutside;
    out.push_back({fs[i].x, fs[i].y, l0, l1, fs[i].t});
    i = j;
  }
}

// ------------------------------------------------------------------ strata

enum Kind : std::uint8_t { kInterior, kInterface, kJunction, kFixed };

struct Stratum {
  Kind kind = kFixed;
  std::vector<std::int32_t> mats;  // sorted material set around the vertex (kOutside included)
};

std::vector<std::int32_t> labels_around_edge(const State& s, std::int32_t a, std::int32_t b,
                                             const std::vector<std::int32_t>& ta, const std::vector<Face>& fa) {
  std::vector<std::int32_t> m;
  for (auto t : ta) {
    const auto& c = s.tets[static_cast<std::size_t>(t)];
    if (std::find(c.begin(), c.end(), b) != c.end()) m.push_back(s.lab[static_cast<std::size_t>(t)]);
  }
  for (const auto& f : fa)
    if ((f.x == b || f.y == b) && f.l1 == kOutside) m.push_back(kOutside);
  (void)a;
  std::sort(m.begin(), m.end());
  m.erase(std::unique(m.begin(), m.end()), m.end());
  return m;
}

Stratum classify(const State& s, std::int32_t v, const std::vector<std::int32_t>& tv, const std::vector<Face>& fv) {
  Stratum st;
  for (auto t : tv) st.mats.push_back(s.lab[static_cast<std::size_t>(t)]);
  for (const auto& f : fv)
    if (f.l1 == kOutside) st.mats.push_back(kOutside);
  std::sort(st.mats.begin(), st.mats.end());
  st.mats.erase(std::unique(st.mats.begin(), st.mats.end()), st.mats.end());
  if (st.mats.size() == 1) {
    st.kind = kInterior;
    return st;
  }
  if (st.mats.size() > 3) return st;
  // The link graph of the interface triangles around v.
  std::vector<std::pair<std::int32_t, std::int32_t>> links;
  for (const auto& f : fv)
    if (f.l0 != f.l1) links.emplace_back(f.x, f.y);
  std::vector<std::int32_t> ends;
  for (const auto& [x, y] : links) ends.push_back(x), ends.push_back(y);
  std::sort(ends.begin(), ends.end());
  std::vector<std::pair<std::int32_t, int>> deg;
  for (std::size_t i = 0; i < ends.size();) {
    std::size_t j = i;
    while (j < ends.size() && ends[j] == ends[i]) ++j;
    deg.emplace_back(ends[i], static_cast<int>(j - i));
    i = j;
  }
  // Connected link graph.
  std::vector<int> parent(deg.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x) x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  };
  auto id = [&](std::int32_t x) {
    return static_cast<int>(std::lower_bound(deg.begin(), deg.end(), std::make_pair(x, 0)) - deg.begin());
  };
  for (const auto& [x, y] : links) parent[static_cast<std::size_t>(find(id(x)))] = find(id(y));
  for (std::size_t i = 1; i < deg.size(); ++i)
    if (find(static_cast<int>(i)) != find(0)) return st;
  int deg3 = 0;
  for (const auto& [x, d] : deg) {
    if (d == 2) continue;
    if (d == 3) {
      ++deg3;
      continue;
    }
    return st;
  }
  if (st.mats.size() == 2 && deg3 == 0) {
    st.kind = kInterface;  // one closed fan of interface triangles: a disk around v
    return st;
  }
  if (st.mats.size() == 3 && deg3 == 2) {
    // Two junction edges, both with all three materials around them.
    int ok = 0;
    for (const auto& [x, d] : deg)
      if (d == 3 && labels_around_edge(s, v, x, tv, fv) == st.mats) ++ok;
    if (ok == 2) st.kind = kJunction;
  }
  return st;
}

// ------------------------------------------------------------------ links

using Key2 = std::pair<std::int32_t, std::int32_t>;
using Key3 = std::array<std::int32_t, 3>;
Key2 k2(std::int32_t x, std::int32_t y) { return x < y ? Key2{x, y} : Key2{y, x}; }
Key3 k3(std::int32_t x, std::int32_t y, std::int32_t z) {
  Key3 k{x, y, z};
  std::sort(k.begin(), k.end());
  return k;
}
template <class T>
void sort_unique(std::vector<T>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}
template <class T>
std::vector<T> intersect(const std::vector<T>& a, const std::vector<T>& b) {
  std::vector<T> r;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(r));
  return r;
}

struct Link {
  std::vector<std::int32_t> v;
  std::vector<Key2> e;
  std::vector<Key3> f;
};

// Link of v in K* = K plus a vertex omega coned over the boundary faces.
Link tet_link(const State& s, std::int32_t v, const std::vector<std::int32_t>& tv, const std::vector<Face>& fv) {
  Link L;
  for (auto t : tv) {
    std::int32_t o[3];
    int k = 0;
    for (auto w : s.tets[static_cast<std::size_t>(t)])
      if (w != v) o[k++] = w;
    for (auto w : o) L.v.push_back(w);
    L.f.push_back(k3(o[0], o[1], o[2]));
  }
  for (const auto& f : fv) {
    L.e.push_back(k2(f.x, f.y));
    if (f.l1 == kOutside) {
      L.v.push_back(kOmega);
      L.e.push_back(k2(f.x, kOmega));
      L.e.push_back(k2(f.y, kOmega));
      L.f.push_back(k3(f.x, f.y, kOmega));
    }
  }
  sort_unique(L.v);
  sort_unique(L.e);
  sort_unique(L.f);
  return L;
}

// Link condition for contracting ab in K*: Lk(a) ∩ Lk(b) = Lk(ab).
bool tet_link_ok(const State& s, std::int32_t a, std::int32_t b, const std::vector<std::int32_t>& ta,
                 const std::vector<Face>& fa, const std::vector<std::int32_t>& tb, const std::vector<Face>& fb) {
  const Link la = tet_link(s, a, ta, fa), lb = tet_link(s, b, tb, fb);
  // Lk(ab): from tets holding a and b (the other two vertices: an edge, both vertices),
  // and from boundary faces holding a and b (omega and the third vertex).
  std::vector<std::int32_t> lv;
  std::vector<Key2> le;
  for (auto t : ta) {
    const auto& c = s.tets[static_cast<std::size_t>(t)];
    if (std::find(c.begin(), c.end(), b) == c.end()) continue;
    const auto o = off_edge(c, a, b);
    lv.push_back(o[0]);
    lv.push_back(o[1]);
    le.push_back(k2(o[0], o[1]));
  }
  for (const auto& f : fa)
    if (f.l1 == kOutside && (f.x == b || f.y == b)) {
      const std::int32_t third = f.x == b ? f.y : f.x;
      lv.push_back(third);
      lv.push_back(kOmega);
      le.push_back(k2(third, kOmega));
    }
  sort_unique(lv);
  sort_unique(le);
  auto cv = intersect(la.v, lb.v);
  cv.erase(std::remove(cv.begin(), cv.end(), a), cv.end());
  cv.erase(std::remove(cv.begin(), cv.end(), b), cv.end());
  if (cv != lv) return false;
  std::vector<Key2> ce;
  for (const auto& e : intersect(la.e, lb.e))
    if (e.first != a && e.first != b && e.second != a && e.second != b) ce.push_back(e);
  if (ce != le) return false;
  for (const auto& f : intersect(la.f, lb.f))
    if (std::find(f.begin(), f.end(), a) == f.end() && std::find(f.begin(), f.end(), b) == f.end()) return false;
  return true;
}

// Link condition on the interface complex S of material pair `pair` (its
// triangles around a and b), with omega coned over S's boundary edges.
template <class InS>
bool surface_link_ok(std::int32_t a, std::int32_t b, const std::vector<Face>& fa, const std::vector<Face>& fb,
                     InS&& in_pair) {
  auto link = [&](const std::vector<Face>& fv, std::vector<std::int32_t>& lv, std::vector<Key2>& le) {
    // Edge (v, x) of S: count S triangles holding it; degree 1 = boundary of S.
    std::map<std::int32_t, int> edge_deg;
    for (const auto& f : fv)
      if (in_pair(f)) {
        ++edge_deg[f.x];
        ++edge_deg[f.y];
        le.push_back(k2(f.x, f.y));
      }
    for (const auto& [x, d] : edge_deg) {
      lv.push_back(x);
      if (d == 1) {
        lv.push_back(kOmega);
        le.push_back(k2(x, kOmega));
      }
    }
    sort_unique(lv);
    sort_unique(le);
  };
  std::vector<std::int32_t> va, vb;
  std::vector<Key2> ea, eb;
  link(fa, va, ea);
  link(fb, vb, eb);
  // Lk(ab) in S*: third vertices of S triangles through ab, omega if ab is on S's boundary.
  std::vector<std::int32_t> lab;
  int n = 0;
  for (const auto& f : fa)
    if (in_pair(f) && (f.x == b || f.y == b)) lab.push_back(f.x == b ? f.y : f.x), ++n;
  if (n == 1) lab.push_back(kOmega);
  sort_unique(lab);
  auto cv = intersect(va, vb);
  cv.erase(std::remove(cv.begin(), cv.end(), a), cv.end());
  cv.erase(std::remove(cv.begin(), cv.end(), b), cv.end());
  if (cv != lab) return false;
  for (const auto& e : intersect(ea, eb))
    if (e.first != a && e.first != b && e.second != a && e.second != b) return false;
  return true;
}

// Link condition on the region of one material: its tets, with omega coned
// over the region's boundary.
bool region_link_ok(const State& s, std::int32_t a, std::int32_t b, const std::vector<std::int32_t>& ta,
                    const std::vector<std::int32_t>& tb, std::int32_t label) {
  std::vector<std::int32_t> ra, rb;
  for (auto t : ta)
    if (s.lab[static_cast<std::size_t>(t)] == label) ra.push_back(t);
  for (auto t : tb)
    if (s.lab[static_cast<std::size_t>(t)] == label) rb.push_back(t);
  // Inside the sub-complex, a face seen by one of its tets only is on its boundary.
  std::vector<Face> fa, fb;
  faces_of(s, a, ra, fa);
  faces_of(s, b, rb, fb);
  return tet_link_ok(s, a, b, ra, fa, rb, fb);
}

// ------------------------------------------------------------------ quality

struct Quality {
  double cos2;  // cos^2 of the angle bound
  // Exact normals in 64-bit integers (lattice differences below 2^14, i.e.
  // leaves up to 8192 voxels: cross products < 2^29, their dot products < 2^62),
  // the comparison with cos^2 in long double.
  bool dihedral_ok(const std::array<L3, 4>& t) const {
    static const int F[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
    std::array<std::array<std::int64_t, 3>, 4> n;
    for (int k = 0; k < 4; ++k) {
      const auto& p0 = t[static_cast<std::size_t>(F[k][0])];
      const auto& p1 = t[static_cast<std::size_t>(F[k][1])];
      const auto& p2 = t[static_cast<std::size_t>(F[k][2])];
      const std::int64_t ux = p1[0] - p0[0], uy = p1[1] - p0[1], uz = p1[2] - p0[2];
      const std::int64_t vx = p2[0] - p0[0], vy = p2[1] - p0[1], vz = p2[2] - p0[2];
      n[static_cast<std::size_t>(k)] = {uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx};
    }
    auto dot = [](const std::array<std::int64_t, 3>& x, const std::array<std::int64_t, 3>& y) {
      return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    };
    for (int k = 0; k < 4; ++k)
      for (int l = k + 1; l < 4; ++l) {
        const std::int64_t d = dot(n[static_cast<std::size_t>(k)], n[static_cast<std::size_t>(l)]);
        if (-d <= 0) continue;  // dihedral angle >= 90°
        const long double dd = static_cast<long double>(d);
        const long double rhs = static_cast<long double>(cos2) * static_cast<long double>(dot(n[static_cast<std::size_t>(k)], n[static_cast<std::size_t>(k)])) *
                                static_cast<long double>(dot(n[static_cast<std::size_t>(l)], n[static_cast<std::size_t>(l)]));
        if (dd * dd > rhs) return false;
      }
    return true;
  }
  static bool small(const std::array<L3, 4>& t) {
    for (int k = 1; k < 4; ++k)
      for (int a = 0; a < 3; ++a)
        if (std::abs(t[static_cast<std::size_t>(k)][a] - t[0][a]) >= (1 << 13)) return false;
    return true;
  }
};

}  // namespace

namespace {

using detail::engine::BoxPiece;
using detail::engine::FaceTargets;
using detail::engine::FacetTargets;
using detail::engine::SimplexPiece;

constexpr int kWitnesses = 6;  // triangles remembered per voxel face (h(I,M) certificates)

struct Decimator {
  State s;
  const Input& in;
  const Options& opt;
  Stats st;
  Quality quality{};
  bool is_material(std::int32_t l) const { return l != kOutside && l != static_cast<std::int32_t>(opt.background); }

  // M -> I: voxel faces of each material, static.
  std::map<std::int32_t, FaceTargets<3>> image;
  std::map<std::int32_t, std::vector<std::int32_t>> image_faces;  // material -> face ids
  // I -> M: per (material, voxel face) entry, up to kWitnesses triangles certifying it.
  struct Entry {
    std::int32_t material;
    std::int32_t face;
    std::array<TriKey, kWitnesses> w;
    std::int8_t n;
  };
  std::vector<Entry> entries;
  Pool entries_of;        // vertex -> entries that may use it
  std::vector<char> frozen;  // vertices that must not move (an entry could not be certified compactly)
  // The paper's single manifold condition: octree leaves of each vertex.
  Pool leaves_of;
  // The outer boundary (faces against the unmeshed outside), for embedding checks.
  std::unordered_set<TriKey, TriKeyHash> outer;
  std::unordered_map<std::int64_t, std::vector<TriKey>> outer_grid;
  static constexpr std::int32_t kCell = 8;  // half voxels per grid cell

  template <class F>
  void for_cells(const TriKey& t, F&& f) const {
    L3 lo = s.pts[static_cast<std::size_t>(t.a)], hi = lo;
    for (auto v : {t.b, t.c})
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], s.pts[static_cast<std::size_t>(v)][k]), hi[k] = std::max(hi[k], s.pts[static_cast<std::size_t>(v)][k]);
    for (std::int32_t z = lo[2] / kCell; z <= hi[2] / kCell; ++z)
      for (std::int32_t y = lo[1] / kCell; y <= hi[1] / kCell; ++y)
        for (std::int32_t x = lo[0] / kCell; x <= hi[0] / kCell; ++x)
          f((static_cast<std::int64_t>(z) << 42) | (static_cast<std::int64_t>(y) << 21) | x);
  }
  void outer_insert(const TriKey& t) {
    outer.insert(t);
    for_cells(t, [&](std::int64_t c) { outer_grid[c].push_back(t); });
  }
  void setup_outer() {
    std::vector<std::int32_t> tv;
    std::vector<Face> fv;
    for (std::size_t v = 0; v < s.pts.size(); ++v) {
      tets_of(s, static_cast<std::int32_t>(v), tv);
      faces_of(s, static_cast<std::int32_t>(v), tv, fv);
      for (const auto& f : fv)
        if (f.l1 == kOutside && static_cast<std::int32_t>(v) < std::min(f.x, f.y)) outer_insert(tri_key(static_cast<std::int32_t>(v), f.x, f.y));
    }
  }
  // Does triangle t (not yet in the mesh) meet the outer boundary anywhere it should not?
  bool outer_clash(const TriKey& t, std::int32_t dying) const {
    bool clash = false;
    auto P = [&](std::int32_t v) { return i3(s.pts[static_cast<std::size_t>(v)]); };
    L3 tlo = s.pts[static_cast<std::size_t>(t.a)], thi = tlo;
    for (auto v : {t.b, t.c})
      for (int k = 0; k < 3; ++k)
        tlo[k] = std::min(tlo[k], s.pts[static_cast<std::size_t>(v)][k]), thi[k] = std::max(thi[k], s.pts[static_cast<std::size_t>(v)][k]);
    for_cells(t, [&](std::int64_t c) {
      if (clash) return;
      auto it = outer_grid.find(c);
      if (it == outer_grid.end()) return;
      for (const auto& o : it->second) {
        if (o.a == dying || o.b == dying || o.c == dying) continue;
        bool apart = false;  // boxes first: most candidates are far
        for (int k = 0; k < 3 && !apart; ++k) {
          const std::int32_t lo = std::min({s.pts[static_cast<std::size_t>(o.a)][k], s.pts[static_cast<std::size_t>(o.b)][k], s.pts[static_cast<std::size_t>(o.c)][k]});
          const std::int32_t hi = std::max({s.pts[static_cast<std::size_t>(o.a)][k], s.pts[static_cast<std::size_t>(o.b)][k], s.pts[static_cast<std::size_t>(o.c)][k]});
          apart = hi < tlo[k] || lo > thi[k];
        }
        if (apart || !outer.count(o)) continue;
        const std::array<std::int32_t, 3> tv{t.a, t.b, t.c}, ov{o.a, o.b, o.c};
        int shared = 0;
        std::int32_t sv = -1;
        for (auto x : tv)
          for (auto y : ov)
            if (x == y) ++shared, sv = x;
        if (shared >= 2) continue;  // along an edge: the fold check covers it
        if (shared == 1) {
          std::array<geom::I3, 3> A, B;
          A[0] = B[0] = P(sv);
          int i = 1, j = 1;
          for (auto x : tv)
            if (x != sv) A[static_cast<std::size_t>(i++)] = P(x);
          for (auto y : ov)
            if (y != sv) B[static_cast<std::size_t>(j++)] = P(y);
          if (geom::triangles_meet_beyond_vertex(A, B)) clash = true;
        } else {
          if (geom::triangles_intersect({P(t.a), P(t.b), P(t.c)}, {P(o.a), P(o.b), P(o.c)})) clash = true;
        }
        if (clash) return;
      }
    });
    return clash;
  }

  // After the collapse, the tetrahedra around every edge of the moved ones
  // turn by exactly 2π (interior edge) or less than 2π (boundary edge):
  // no fold. (Only collapses on the outer boundary can fold.)
  bool no_fold(std::int32_t a, std::int32_t b) const {
    auto after = [&](std::int32_t t) {  // vertices of tet t after the collapse, or nullopt if it dies
      std::array<std::int32_t, 4> c = s.tets[static_cast<std::size_t>(t)];
      const bool has_a = std::find(c.begin(), c.end(), a) != c.end(), has_b = std::find(c.begin(), c.end(), b) != c.end();
      if (has_a && has_b) return std::optional<std::array<std::int32_t, 4>>{};
      for (auto& v : c)
        if (v == a) v = b;
      return std::optional<std::array<std::int32_t, 4>>{c};
    };
    std::vector<Key2> edges;
    for (auto t : ta) {
      auto c = after(t);
      if (!c) continue;
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) edges.push_back(k2((*c)[static_cast<std::size_t>(i)], (*c)[static_cast<std::size_t>(j)]));
    }
    sort_unique(edges);
    std::vector<std::int32_t> around;
    for (const auto& [p, q] : edges) {
      // Tets around (p, q) after the collapse: from p's list, plus a's moved ones if p == b.
      around.clear();
      auto collect = [&](std::int32_t v) {
        for (const std::int32_t* it = s.inc.begin(static_cast<std::size_t>(v)); it != s.inc.end(static_cast<std::size_t>(v)); ++it)
          if (s.alive[static_cast<std::size_t>(*it)]) around.push_back(*it);
      };
      collect(p == a ? b : p);
      if (p == b || q == b) collect(a);
      sort_unique(around);
      double sum = 0;
      std::vector<Key2> opp;
      int n = 0;
      for (auto t : around) {
        auto c = after(t);
        if (!c) continue;
        if (std::find(c->begin(), c->end(), p) == c->end() || std::find(c->begin(), c->end(), q) == c->end()) continue;
        std::int32_t o[2];
        int k = 0;
        for (auto v : *c)
          if (v != p && v != q) o[k++] = v;
        // Dihedral angle at edge pq between the faces (p,q,o0) and (p,q,o1).
        const auto& P = s.u[static_cast<std::size_t>(p)];
        const auto& Q = s.u[static_cast<std::size_t>(q)];
        const auto e = geom::sub<3>(Q, P);
        auto perp = [&](std::int32_t v) {
          auto w = geom::sub<3>(s.u[static_cast<std::size_t>(v)], P);
          const double f = geom::dot<3>(w, e) / geom::dot<3>(e, e);
          for (int x = 0; x < 3; ++x) w[x] -= f * e[x];
          return w;
        };
        const auto w0 = perp(o[0]), w1 = perp(o[1]);
        const auto cr = geom::cross(w0, w1);
        sum += std::atan2(std::sqrt(geom::dot<3>(cr, cr)), geom::dot<3>(w0, w1));
        opp.push_back(k2(p, o[0]));
        opp.push_back(k2(p, o[1]));
        ++n;
      }
      // Faces around the edge = distinct opposite vertices; a closed cycle has as many as tets.
      std::vector<std::int32_t> ov;
      for (const auto& x : opp) ov.push_back(x.first == p ? x.second : x.first);
      sort_unique(ov);
      const bool interior = static_cast<int>(ov.size()) == n;
      const double two_pi = 2 * std::numbers::pi;
      if (interior ? std::abs(sum - two_pi) > 1e-6 : sum > two_pi - 1e-9) return false;
    }
    return true;
  }

  Decimator(fill::LatticeTets& m, const Input& input, const Options& o) : in(input), opt(o) {
    s.pts = m.points;
    s.tets = m.tets;
    s.lab.assign(m.labels.begin(), m.labels.end());
    s.alive.assign(s.tets.size(), 1);
    s.u.resize(s.pts.size());
    for (std::size_t i = 0; i < s.pts.size(); ++i) s.u[i] = in.rooted->to_u(s.pts[i]);
    s.inc.init(s.pts.size());
    for (std::size_t t = 0; t < s.tets.size(); ++t)
      for (auto v : s.tets[t]) s.inc.add(static_cast<std::size_t>(v), static_cast<std::int32_t>(t));
    // A hair above the bound, so that a floating-point measurement of an angle
    // accepted exactly at the bound still reads >= the bound.
    const double c = std::cos((opt.angle + 1e-6) * std::numbers::pi / 180.0);
    quality.cos2 = c * c;
  }

  std::vector<std::array<std::int64_t, 3>> ipoints_of(const std::vector<Vec<3>>& pts) const {
    std::vector<std::array<std::int64_t, 3>> ip(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i)
      for (int a = 0; a < 3; ++a) ip[i][a] = std::llround(pts[i][a] * detail::kPredicateScale);
    return ip;
  }

  // Targets made of a few triangles (by vertex ids of the current mesh).
  FacetTargets<3> small_targets(const std::vector<TriKey>& tris) const {
    std::vector<Vec<3>> pts;
    std::vector<detail::MeshFacet<3>> facets;
    std::vector<std::int32_t> ids;
    for (const auto& t : tris) {
      const auto base = static_cast<std::int32_t>(pts.size());
      pts.push_back(s.u[static_cast<std::size_t>(t.a)]);
      pts.push_back(s.u[static_cast<std::size_t>(t.b)]);
      pts.push_back(s.u[static_cast<std::size_t>(t.c)]);
      ids.push_back(static_cast<std::int32_t>(facets.size()));
      facets.push_back({0, 0, {base, base + 1, base + 2}});
    }
    FacetTargets<3> ft;
    // Shared vertices must share ids for coplanar partners: merge by position.
    std::vector<std::int32_t> remap(pts.size());
    std::vector<Vec<3>> uniq;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      std::int32_t k = -1;
      for (std::size_t j = 0; j < uniq.size(); ++j)
        if (uniq[j] == pts[i]) k = static_cast<std::int32_t>(j);
      if (k < 0) k = static_cast<std::int32_t>(uniq.size()), uniq.push_back(pts[i]);
      remap[i] = k;
    }
    for (auto& f : facets)
      for (auto& v : f.v) v = remap[static_cast<std::size_t>(v)];
    ft.build(facets, ids, uniq, ipoints_of(uniq), 0.0);
    return ft;
  }

  BoxPiece<3> face_piece(std::int32_t f) const {
    const auto& F = (*in.faces)[static_cast<std::size_t>(f)];
    geom::BoxFace<3> r;
    r.axis = F.axis;
    r.c = static_cast<double>(F.p[static_cast<std::size_t>(F.axis)]);
    for (int b = 0; b < 3; ++b) {
      if (b == F.axis) {
        r.lo[b] = r.hi[b] = r.c;
      } else {
        r.lo[b] = static_cast<double>(F.p[static_cast<std::size_t>(b)]);
        r.hi[b] = r.lo[b] + 1.0;
      }
    }
    return BoxPiece<3>::from(r);
  }

  double centre_dist(const BoxPiece<3>& p, const TriKey& t) const {
    const auto m = p.centre();
    return geom::point_triangle_dist2(m, s.u[static_cast<std::size_t>(t.a)], s.u[static_cast<std::size_t>(t.b)], s.u[static_cast<std::size_t>(t.c)]);
  }

  // Keeps the witnesses that can matter (within bound + diameter of the face),
  // nearest first, at most kWitnesses; true if they certify the face.
  bool certify_entry(const BoxPiece<3>& piece, std::vector<TriKey>& cand, std::array<TriKey, kWitnesses>& out,
                     std::int8_t& n) const {
    const double reach = opt.h_im + std::sqrt(2.0) + 1e-9;
    std::vector<std::pair<double, TriKey>> d;
    for (const auto& t : cand) {
      const double x = centre_dist(piece, t);
      if (x <= reach * reach) d.emplace_back(x, t);
    }
    std::sort(d.begin(), d.end(), [](const auto& x, const auto& y) {
      return x.first < y.first || (x.first == y.first && std::tie(x.second.a, x.second.b, x.second.c) < std::tie(y.second.a, y.second.b, y.second.c));
    });
    d.erase(std::unique(d.begin(), d.end(), [](const auto& x, const auto& y) { return x.second == y.second; }), d.end());
    if (d.size() > static_cast<std::size_t>(kWitnesses)) d.resize(kWitnesses);
    std::vector<TriKey> w;
    for (const auto& [x, t] : d) w.push_back(t);
    if (w.empty()) return false;
    // The shortest certifying prefix: fewer witnesses, fewer re-certifications later.
    std::vector<std::pair<BoxPiece<3>, int>> stack;
    for (std::size_t k : {std::size_t(1), std::size_t(2), w.size()}) {
      if (k > w.size()) continue;
      const std::vector<TriKey> prefix(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(k));
      const auto targets = small_targets(prefix);
      if (!detail::engine::certify_piece<3>(piece, targets, opt.h_im, 1e-3, stack)) continue;
      n = static_cast<std::int8_t>(k);
      for (std::size_t j = 0; j < k; ++j) out[j] = prefix[j];
      return true;
    }
    return false;
  }

  void setup_fidelity() {
    const Vec<3> one{1.0, 1.0, 1.0};
    for (std::size_t i = 0; i < in.faces->size(); ++i) {
      const auto& f = (*in.faces)[i];
      for (std::int32_t l : {static_cast<std::int32_t>(f.below), static_cast<std::int32_t>(f.above)})
        if (l != static_cast<std::int32_t>(opt.background)) image_faces[l].push_back(static_cast<std::int32_t>(i));
    }
    for (const auto& [l, ids] : image_faces) image[l].build(*in.faces, ids, in.grid->dims, one);
    // The boundary triangles of each material in the filled mesh.
    std::map<std::int32_t, std::vector<TriKey>> tris;
    {
      std::vector<std::int32_t> tv;
      std::vector<Face> fv;
      for (std::size_t v = 0; v < s.pts.size(); ++v) {
        tets_of(s, static_cast<std::int32_t>(v), tv);
        faces_of(s, static_cast<std::int32_t>(v), tv, fv);
        for (const auto& f : fv) {
          if (f.l0 == f.l1 || static_cast<std::int32_t>(v) > std::min(f.x, f.y)) continue;  // each face once, at its lowest vertex
          const TriKey k = tri_key(static_cast<std::int32_t>(v), f.x, f.y);
          for (std::int32_t l : {f.l0, f.l1})
            if (is_material(l)) tris[l].push_back(k);
        }
      }
    }
    entries_of.init(s.pts.size());
    frozen.assign(s.pts.size(), 0);
    for (const auto& material_faces : image_faces) {
      // Named, not structured, bindings: they are captured below (clang < 16).
      const std::int32_t l = material_faces.first;
      const auto& ids = material_faces.second;
      auto& tl = tris[l];
      // BVH over this material's triangles to find candidates near each face.
      std::vector<geom::P<3>> lo(tl.size()), hi(tl.size());
      for (std::size_t k = 0; k < tl.size(); ++k) {
        const auto& a = s.u[static_cast<std::size_t>(tl[k].a)];
        const auto& b = s.u[static_cast<std::size_t>(tl[k].b)];
        const auto& c = s.u[static_cast<std::size_t>(tl[k].c)];
        for (int x = 0; x < 3; ++x) lo[k][x] = std::min({a[x], b[x], c[x]}), hi[k][x] = std::max({a[x], b[x], c[x]});
      }
      geom::Bvh<3> bvh;
      bvh.build(lo, hi);
      std::vector<Entry> local(ids.size());
      std::vector<char> ok(ids.size(), 0);
      std::vector<std::vector<TriKey>> fallback(ids.size());
      tbb::parallel_for(std::size_t(0), ids.size(), [&](std::size_t k) {
        const auto piece = face_piece(ids[k]);
        geom::P<3> qlo = piece.c[0], qhi = piece.c[3];
        for (int x = 0; x < 3; ++x) qlo[x] -= opt.h_im + 1e-9, qhi[x] += opt.h_im + 1e-9;
        std::vector<TriKey> cand;
        bvh.overlapping(qlo, qhi, [&](std::int32_t t) { cand.push_back(tl[static_cast<std::size_t>(t)]); });
        Entry e{l, ids[k], {}, 0};
        ok[k] = certify_entry(piece, cand, e.w, e.n);
        local[k] = e;
        if (!ok[k]) fallback[k] = cand;
      });
      for (std::size_t k = 0; k < ids.size(); ++k) {
        if (!ok[k]) {
          // Certified only by many triangles: keep them all still.
          for (const auto& t : fallback[k]) frozen[static_cast<std::size_t>(t.a)] = frozen[static_cast<std::size_t>(t.b)] = frozen[static_cast<std::size_t>(t.c)] = 1;
          continue;
        }
        const auto id = static_cast<std::int32_t>(entries.size());
        entries.push_back(local[k]);
        add_entry_refs(id);
      }
    }
  }

  void add_entry_refs(std::int32_t id) {
    const auto& e = entries[static_cast<std::size_t>(id)];
    for (int k = 0; k < e.n; ++k)
      for (auto v : {e.w[static_cast<std::size_t>(k)].a, e.w[static_cast<std::size_t>(k)].b, e.w[static_cast<std::size_t>(k)].c})
        entries_of.add(static_cast<std::size_t>(v), id);
  }

  void setup_leaves() {
    leaves_of.init(s.pts.size());
    const auto& T = *in.tree;
    for (std::size_t v = 0; v < s.pts.size(); ++v) {
      const auto& p = s.pts[v];
      std::int32_t lo[3], n[3];
      for (int a = 0; a < 3; ++a) {
        // Voxels whose closed cube contains the half-voxel lattice point.
        if (p[a] % 2 == 0) lo[a] = p[a] / 2 - 1, n[a] = 2;
        else lo[a] = (p[a] - 1) / 2, n[a] = 1;
      }
      std::vector<std::int32_t> ls;
      for (int z = 0; z < n[2]; ++z)
        for (int y = 0; y < n[1]; ++y)
          for (int x = 0; x < n[0]; ++x) {
            const octree::Point<3> q{lo[0] + x, lo[1] + y, lo[2] + z};
            const auto leaf = T.find_or_none(q);
            if (leaf >= 0) ls.push_back(static_cast<std::int32_t>(leaf));
          }
      sort_unique(ls);
      for (auto l : ls) leaves_of.add(v, l);
    }
  }

  // The image's stratum `mats` (two materials: their voxel faces; three: the
  // voxel edges where all three meet) inside the closed union of the leaves is
  // one disk (one arc).
  bool single_manifold(const std::vector<std::int32_t>& leaves, const std::vector<std::int32_t>& mats) const {
    auto label = [&](std::int32_t m) { return m == kOutside ? static_cast<std::int32_t>(opt.background) : m; };
    const auto& T = *in.tree;
    const auto& R = *in.rooted;
    std::int64_t volume = 0;
    for (auto l : leaves) volume += std::int64_t(1) << (3 * T.levels[static_cast<std::size_t>(l)]);
    if (volume > 32768) return false;  // too big to test cheaply: refuse, conservatively
    // Global lattice point ids (root-local voxel corners).
    const std::int64_t side = std::int64_t(T.root_size()) + 1;
    auto pid = [&](std::int64_t x, std::int64_t y, std::int64_t z) { return x + side * (y + side * z); };
    if (mats.size() == 2) {
      const std::int32_t A = label(mats[0]), B = label(mats[1]);
      std::vector<std::array<std::int64_t, 4>> quads;
      for (auto l : leaves) {
        const auto a = T.anchor(static_cast<std::size_t>(l));
        const std::int32_t sz = T.leaf_size(static_cast<std::size_t>(l));
        for (int ax = 0; ax < 3; ++ax) {
          const int b = (ax + 1) % 3, c = (ax + 2) % 3;
          for (std::int32_t k = 0; k <= sz; ++k)
            for (std::int32_t v = 0; v < sz; ++v)
              for (std::int32_t w = 0; w < sz; ++w) {
                octree::Point<3> hi = a, lo;
                hi[ax] += k, hi[b] += w, hi[c] += v;
                lo = hi;
                lo[ax] -= 1;
                const std::int32_t l0 = R.at(lo), l1 = R.at(hi);
                if (!((l0 == A && l1 == B) || (l0 == B && l1 == A))) continue;
                std::array<std::int64_t, 4> q{};
                const int db[4] = {0, 1, 1, 0}, dc[4] = {0, 0, 1, 1};
                for (int j = 0; j < 4; ++j) {
                  octree::Point<3> p = hi;
                  p[b] += db[j];
                  p[c] += dc[j];
                  q[static_cast<std::size_t>(j)] = pid(p[0], p[1], p[2]);
                }
                quads.push_back(q);
              }
        }
      }
      sort_unique(quads);
      return surface::disk_test(quads).disk;
    }
    // Junction: voxel edges whose four voxels hold all three labels.
    std::vector<std::array<std::int64_t, 2>> segs;
    std::vector<std::int32_t> want;
    for (auto m : mats) want.push_back(label(m));
    sort_unique(want);
    for (auto l : leaves) {
      const auto a = T.anchor(static_cast<std::size_t>(l));
      const std::int32_t sz = T.leaf_size(static_cast<std::size_t>(l));
      for (int ax = 0; ax < 3; ++ax) {
        const int b = (ax + 1) % 3, c = (ax + 2) % 3;
        for (std::int32_t k = 0; k < sz; ++k)
          for (std::int32_t v = 0; v <= sz; ++v)
            for (std::int32_t w = 0; w <= sz; ++w) {
              octree::Point<3> p = a;
              p[ax] += k, p[b] += w, p[c] += v;
              std::vector<std::int32_t> ls;
              for (int q = 0; q < 4; ++q) {
                octree::Point<3> r = p;
                r[b] -= (q & 1) ? 0 : 1;
                r[c] -= (q & 2) ? 0 : 1;
                ls.push_back(R.at(r));
              }
              sort_unique(ls);
              if (ls != want) continue;
              octree::Point<3> e = p;
              e[ax] += 1;
              segs.push_back({pid(p[0], p[1], p[2]), pid(e[0], e[1], e[2])});
            }
      }
    }
    sort_unique(segs);
    return surface::arc_test(segs).disk;
  }

  // ---------------------------------------------------------------- collapse

  std::vector<std::int32_t> ta, tb;
  std::vector<Face> fa, fb;

  bool try_collapse(std::int32_t a, std::int32_t b) {
    ++st.attempts;
    // Cheapest and most selective first: the quality of the tetrahedra that move.
    tets_of(s, a, ta);
    for (auto t : ta) {
      const auto& c = s.tets[static_cast<std::size_t>(t)];
      if (std::find(c.begin(), c.end(), b) != c.end()) continue;
      std::array<L3, 4> p;
      for (int k = 0; k < 4; ++k) p[static_cast<std::size_t>(k)] = s.pts[static_cast<std::size_t>(c[static_cast<std::size_t>(k)] == a ? b : c[static_cast<std::size_t>(k)])];
      if (!Quality::small(p)) throw Failure("decimation: leaf too large for 64-bit predicates");
      if (orient64(p) <= 0 || !quality.dihedral_ok(p)) {
        ++st.rejected_quality;
        return false;
      }
    }
    faces_of(s, a, ta, fa);
    const Stratum sa = classify(s, a, ta, fa);
    if (sa.kind == kFixed || (sa.kind != kInterior && frozen[static_cast<std::size_t>(a)])) {
      ++st.rejected_stratum;
      return false;
    }
    if (sa.kind != kInterior && labels_around_edge(s, a, b, ta, fa) != sa.mats) {
      ++st.rejected_stratum;
      return false;
    }
    tets_of(s, b, tb);
    faces_of(s, b, tb, fb);
    if (!tet_link_ok(s, a, b, ta, fa, tb, fb)) {
      ++st.rejected_link;
      return false;
    }
    if (sa.kind != kInterior) {
      std::vector<Key2> pairs;
      for (std::size_t i = 0; i < sa.mats.size(); ++i)
        for (std::size_t j = i + 1; j < sa.mats.size(); ++j) pairs.push_back({sa.mats[i], sa.mats[j]});
      for (const auto& pr : pairs)
        if (!surface_link_ok(a, b, fa, fb, [&](const Face& f) { return f.l0 != f.l1 && k2(f.l0, f.l1) == pr; })) {
          ++st.rejected_link;
          return false;
        }
      // Each material's region and its whole boundary complex keep their topology too.
      for (auto L : sa.mats) {
        if (L == kOutside) continue;
        if (!region_link_ok(s, a, b, ta, tb, L) ||
            !surface_link_ok(a, b, fa, fb, [&](const Face& f) { return f.l0 != f.l1 && (f.l0 == L || f.l1 == L); })) {
          ++st.rejected_link;
          return false;
        }
      }
      // The tetrahedra that vanish (those on ab) must not join two different
      // interfaces into a new one: across their two faces off ab, one side
      // must carry the vanishing tet's own label.
      for (auto t : ta) {
        const auto& c = s.tets[static_cast<std::size_t>(t)];
        if (std::find(c.begin(), c.end(), b) == c.end()) continue;
        const auto o = off_edge(c, a, b);
        const std::int32_t l = s.lab[static_cast<std::size_t>(t)];
        auto across = [&](const std::vector<Face>& fv) {
          for (const auto& f : fv)
            if (k2(f.x, f.y) == k2(o[0], o[1])) return f.l0 == l ? f.l1 : f.l0;
          return kOutside;
        };
        if (across(fa) != l && across(fb) != l) {
          ++st.rejected_link;
          return false;
        }
      }
      if (sa.kind == kJunction) {
        // Junction curve: a and b share no curve neighbour.
        auto curve = [&](std::int32_t v, const std::vector<std::int32_t>& tv, const std::vector<Face>& fv) {
          std::vector<std::int32_t> nb;
          for (const auto& f : fv)
            for (auto x : {f.x, f.y}) nb.push_back(x);
          sort_unique(nb);
          std::vector<std::int32_t> out;
          for (auto x : nb)
            if (labels_around_edge(s, v, x, tv, fv) == sa.mats) out.push_back(x);
          return out;
        };
        auto ca = curve(a, ta, fa), cb = curve(b, tb, fb);
        for (auto x : intersect(ca, cb))
          if (x != a && x != b) {
            ++st.rejected_link;
            return false;
          }
      }
    }
    // Embedding: collapses on the outer boundary must not fold it or make it
    // run into itself.
    const bool on_outer = std::find(sa.mats.begin(), sa.mats.end(), kOutside) != sa.mats.end();
    if (on_outer) {
      if (!no_fold(a, b)) {
        ++st.rejected_embedding;
        return false;
      }
      for (const auto& f : fa)
        if (f.l1 == kOutside && f.x != b && f.y != b && outer_clash(tri_key(b, f.x, f.y), a)) {
          ++st.rejected_embedding;
          return false;
        }
    }
    // Fidelity, only when boundary triangles move.
    std::vector<std::pair<std::int32_t, Entry>> updates;
    if (sa.kind != kInterior) {
      std::vector<std::pair<TriKey, std::array<std::int32_t, 2>>> moved;  // new triangle (b,x,y), its labels
      for (const auto& f : fa) {
        if (f.l0 == f.l1 || f.x == b || f.y == b) continue;
        moved.push_back({tri_key(b, f.x, f.y), {f.l0, f.l1}});
      }
      std::vector<std::pair<SimplexPiece<3>, int>> sstack;
      for (const auto& [t, ls] : moved)
        for (auto l : ls) {
          if (!is_material(l)) continue;
          SimplexPiece<3> piece;
          piece.c = {s.u[static_cast<std::size_t>(t.a)], s.u[static_cast<std::size_t>(t.b)], s.u[static_cast<std::size_t>(t.c)]};
          auto it = image.find(l);
          if (it == image.end() || !detail::engine::certify_piece<3>(piece, it->second, opt.h_mi, 1e-3, sstack)) {
            ++st.rejected_mesh_to_image;
            return false;
          }
        }
      // h(I,M): voxel faces whose witnesses die get new ones.
      std::vector<std::int32_t> affected(entries_of.begin(static_cast<std::size_t>(a)), entries_of.end(static_cast<std::size_t>(a)));
      sort_unique(affected);
      for (auto id : affected) {
        const Entry& e = entries[static_cast<std::size_t>(id)];
        bool hit = false;
        for (int k = 0; k < e.n; ++k) {
          const auto& w = e.w[static_cast<std::size_t>(k)];
          hit |= w.a == a || w.b == a || w.c == a;
        }
        if (!hit) continue;
        std::vector<TriKey> cand;
        for (int k = 0; k < e.n; ++k) {
          const auto& w = e.w[static_cast<std::size_t>(k)];
          if (w.a != a && w.b != a && w.c != a) cand.push_back(w);
        }
        for (const auto& [t, ls] : moved)
          if (ls[0] == e.material || ls[1] == e.material) cand.push_back(t);
        for (const auto& f : fb)
          if (f.l0 != f.l1 && (f.l0 == e.material || f.l1 == e.material) && f.x != a && f.y != a) cand.push_back(tri_key(b, f.x, f.y));
        Entry ne = e;
        if (!certify_entry(face_piece(e.face), cand, ne.w, ne.n)) {
          ++st.rejected_image_to_mesh;
          return false;
        }
        updates.emplace_back(id, ne);
      }
    }
    // The paper's single manifold condition on the union of the vertices' leaves.
    std::vector<std::int32_t> leaves;
    if (sa.kind != kInterior) {
      leaves.assign(leaves_of.begin(static_cast<std::size_t>(a)), leaves_of.end(static_cast<std::size_t>(a)));
      leaves.insert(leaves.end(), leaves_of.begin(static_cast<std::size_t>(b)), leaves_of.end(static_cast<std::size_t>(b)));
      sort_unique(leaves);
      if (opt.single_manifold && !single_manifold(leaves, sa.mats)) {
        ++st.rejected_manifold;
        return false;
      }
    }
    // Commit.
    if (on_outer)
      for (const auto& f : fa)
        if (f.l1 == kOutside) {
          outer.erase(tri_key(a, f.x, f.y));
          if (f.x != b && f.y != b) outer_insert(tri_key(b, f.x, f.y));
        }
    for (auto t : ta) {
      auto& c = s.tets[static_cast<std::size_t>(t)];
      if (std::find(c.begin(), c.end(), b) != c.end()) {
        s.alive[static_cast<std::size_t>(t)] = 0;
        for (auto v : c)
          if (v != a) s.inc.remove(static_cast<std::size_t>(v), t);
        continue;
      }
      for (auto& v : c)
        if (v == a) v = b;
      s.inc.add(static_cast<std::size_t>(b), t);
    }
    s.inc.clear(static_cast<std::size_t>(a));
    for (auto& [id, ne] : updates) {
      entries[static_cast<std::size_t>(id)] = ne;
      add_entry_refs(id);
    }
    if (sa.kind != kInterior) {
      leaves_of.clear(static_cast<std::size_t>(b));
      for (auto l : leaves) leaves_of.add(static_cast<std::size_t>(b), l);
    }
    ++st.accepted;
    if (debug_topology) check_topology_after(a, b, sa);
    return true;
  }

  // Debugging aid (HORD_DEBUG_TOPOLOGY=1): recompute every invariant after
  // each collapse and report the first that changes the topology.
  bool debug_topology = std::getenv("HORD_DEBUG_TOPOLOGY") != nullptr;
  std::optional<TopologyInvariants> last_topology;
  void check_topology_after(std::int32_t a, std::int32_t b, const Stratum& sa) {
    Mesh<3> m;
    for (const auto& p : s.pts) m.points.push_back({double(p[0]), double(p[1]), double(p[2])});
    for (std::size_t t = 0; t < s.tets.size(); ++t)
      if (s.alive[t]) m.cells.push_back(s.tets[t]), m.labels.push_back(s.lab[t]);
    auto inv = mesh_topology(m, static_cast<std::int32_t>(opt.background));
    if (last_topology) {
      auto mism = compare_topology(*last_topology, inv);
      if (!mism.empty()) {
        std::fprintf(stderr, "collapse %d -> %d (kind %d, mats", a, b, int(sa.kind));
        for (auto x : sa.mats) std::fprintf(stderr, " %d", x);
        std::fprintf(stderr, ") changed topology: %s\n", mism[0].c_str());
        tets_of(s, b, tb);
        faces_of(s, b, tb, fb);
        const Stratum sb = classify(s, b, tb, fb);
        std::fprintf(stderr, "  b kind %d mats", int(sb.kind));
        for (auto x : sb.mats) std::fprintf(stderr, " %d", x);
        std::fprintf(stderr, "\n");
      }
    }
    last_topology = inv;
  }

  std::int64_t len2(std::int32_t a, std::int32_t b) const {
    const auto& p = s.pts[static_cast<std::size_t>(a)];
    const auto& q = s.pts[static_cast<std::size_t>(b)];
    std::int64_t d = 0;
    for (int k = 0; k < 3; ++k) d += std::int64_t(p[k] - q[k]) * (p[k] - q[k]);
    return d;
  }

  void run() {
    if (debug_topology) check_topology_after(-1, -1, Stratum{});
    setup_fidelity();
    setup_leaves();
    setup_outer();
    using Item = std::tuple<std::int64_t, std::int32_t, std::int32_t>;  // length^2, a < b
    std::vector<char> dead(s.pts.size(), 0);
    auto edges_of = [&](std::int32_t v, std::vector<std::int32_t>& out) {
      out.clear();
      for (const std::int32_t* p = s.inc.begin(static_cast<std::size_t>(v)); p != s.inc.end(static_cast<std::size_t>(v)); ++p)
        if (s.alive[static_cast<std::size_t>(*p)])
          for (auto w : s.tets[static_cast<std::size_t>(*p)])
            if (w != v) out.push_back(w);
      sort_unique(out);
    };
    std::vector<std::int32_t> nb;
    // A failed collapse is retried only when the star of one of its vertices
    // changed since: changed[v] = number of accepted collapses when v's star last changed.
    std::vector<std::int64_t> changed(s.pts.size(), 0);
    std::int64_t previous_pass_start = -1;
    for (st.passes = 1;; ++st.passes) {
      std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
      for (std::size_t v = 0; v < s.pts.size(); ++v) {
        if (dead[v] || changed[v] < previous_pass_start) continue;  // nothing new around v
        edges_of(static_cast<std::int32_t>(v), nb);
        for (auto w : nb)
          if (w > static_cast<std::int32_t>(v) &&
              std::max(changed[v], changed[static_cast<std::size_t>(w)]) >= previous_pass_start)
            heap.emplace(len2(static_cast<std::int32_t>(v), w), static_cast<std::int32_t>(v), w);
      }
      const std::int64_t before = st.accepted;
      previous_pass_start = before;
      const std::size_t total = heap.size();
      std::size_t done = 0;
      while (!heap.empty()) {
        const auto [l2, a, b] = heap.top();
        heap.pop();
        if (opt.progress && (++done & 0xffff) == 0) opt.progress(std::min(0.99, static_cast<double>(done) / static_cast<double>(total + 1)));
        if (dead[static_cast<std::size_t>(a)] || dead[static_cast<std::size_t>(b)]) continue;
        bool edge = false;  // still an edge of the mesh?
        for (const std::int32_t* p = s.inc.begin(static_cast<std::size_t>(a)); p != s.inc.end(static_cast<std::size_t>(a)) && !edge; ++p)
          if (s.alive[static_cast<std::size_t>(*p)]) {
            const auto& c = s.tets[static_cast<std::size_t>(*p)];
            edge = std::find(c.begin(), c.end(), b) != c.end();
          }
        if (!edge) continue;
        // Move the vertex of the higher index first (deterministic), then the other.
        std::int32_t from = b, to = a;
        bool ok = try_collapse(from, to);
        if (!ok) std::swap(from, to), ok = try_collapse(from, to);
        if (!ok) continue;
        dead[static_cast<std::size_t>(from)] = 1;
        edges_of(to, nb);
        changed[static_cast<std::size_t>(to)] = st.accepted;
        for (auto w : nb) changed[static_cast<std::size_t>(w)] = st.accepted;
        for (auto w : nb) heap.emplace(len2(to, w), std::min(to, w), std::max(to, w));
      }
      if (st.accepted == before) break;
    }
  }

  void compact(fill::LatticeTets& m) const {
    fill::LatticeTets out;
    compact_cells(s.pts, s.tets, s.alive, s.lab, out.points, out.tets, out.labels);
    m = std::move(out);
  }
};

}  // namespace

Stats decimate(fill::LatticeTets& mesh, const Input& input, const Options& options) {
  Decimator d(mesh, input, options);
  d.run();
  d.compact(mesh);
  return d.st;
}

}  // namespace hord::decimate
