#include "decimate/decimate_2d.hpp"
#include "decimate/edge_length_rule.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <queue>
#include <unordered_map>
#include <unordered_set>

#include "check/distance_engine.hpp"
#include "decimate/compact.hpp"
#include "decimate/vertex_lists.hpp"
#include "geometry/intersect.hpp"
#include "geometry/predicates.hpp"

namespace hord::decimate {

namespace {

using L2 = octree::Lattice<2>;
using detail::engine::BoxPiece;
using detail::engine::FaceTargets;
using detail::engine::FacetTargets;
using detail::engine::SimplexPiece;
constexpr std::int32_t kOut = -1;    // the unmeshed outside, as a label
constexpr std::int32_t kOmega = -2;  // the dummy vertex coned over a complex's boundary
constexpr int kWitnesses = 4;        // segments remembered per pixel edge (h(I,M) certificates)

std::uint64_t edge_key(std::int32_t x, std::int32_t y) {
  if (x > y) std::swap(x, y);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(x)) << 32) | static_cast<std::uint32_t>(y);
}

std::int64_t orient(const L2& a, const L2& b, const L2& c) {
  return (std::int64_t(b[0]) - a[0]) * (std::int64_t(c[1]) - a[1]) - (std::int64_t(b[1]) - a[1]) * (std::int64_t(c[0]) - a[0]);
}

struct Tri {
  std::array<std::int32_t, 3> v;
  std::int32_t lab;
  bool has(std::int32_t x) const { return v[0] == x || v[1] == x || v[2] == x; }
};

// The edge v -> w with the labels on its left and right (kOut: no triangle).
struct Spoke {
  std::int32_t w, left, right;
  bool interface() const { return left != right; }
  bool operator<(const Spoke& o) const { return std::tie(w, left, right) < std::tie(o.w, o.left, o.right); }
  bool operator==(const Spoke& o) const = default;
};

std::vector<Spoke> spokes_of(std::int32_t v, const std::vector<Tri>& tv) {
  std::vector<Spoke> out;
  auto at = [&](std::int32_t w) -> Spoke& {
    for (auto& s : out)
      if (s.w == w) return s;
    out.push_back({w, kOut, kOut});
    return out.back();
  };
  for (const auto& t : tv) {
    int k = 0;
    while (t.v[static_cast<std::size_t>(k)] != v) ++k;
    const std::int32_t x = t.v[static_cast<std::size_t>((k + 1) % 3)], y = t.v[static_cast<std::size_t>((k + 2) % 3)];
    at(x).left = t.lab;   // v -> x runs along t counter-clockwise: t on its left
    at(y).right = t.lab;  // y -> v does: t on the right of v -> y
  }
  return out;
}

// Link of v in the sub-complex of triangles satisfying `in`, with omega coned
// over the sub-complex's boundary edges.
struct Link {
  std::vector<std::int32_t> verts;
  std::vector<std::uint64_t> edges;
};
template <class In>
Link link_of(std::int32_t v, const std::vector<Tri>& tv, In&& in) {
  Link l;
  std::vector<std::pair<std::int32_t, int>> count;  // neighbour -> triangles of the sub-complex on v-w
  auto bump = [&](std::int32_t w) {
    for (auto& c : count)
      if (c.first == w) return void(++c.second);
    count.emplace_back(w, 1);
  };
  for (const auto& t : tv) {
    if (!in(t)) continue;
    std::int32_t o[2];
    int k = 0;
    for (auto x : t.v)
      if (x != v) o[k++] = x;
    l.verts.push_back(o[0]), l.verts.push_back(o[1]);
    l.edges.push_back(edge_key(o[0], o[1]));
    bump(o[0]), bump(o[1]);
  }
  for (const auto& [w, c] : count)
    if (c == 1) l.verts.push_back(kOmega), l.edges.push_back(edge_key(w, kOmega));
  std::sort(l.verts.begin(), l.verts.end());
  l.verts.erase(std::unique(l.verts.begin(), l.verts.end()), l.verts.end());
  std::sort(l.edges.begin(), l.edges.end());
  return l;
}

// Lk(a) ∩ Lk(b) = Lk(ab) in the sub-complex (with omega).
template <class In>
bool link_condition(std::int32_t a, std::int32_t b, const std::vector<Tri>& ta, const std::vector<Tri>& tb, In&& in) {
  const Link la = link_of(a, ta, in), lb = link_of(b, tb, in);
  std::vector<std::int32_t> ab;
  int on_ab = 0;
  for (const auto& t : ta)
    if (in(t) && t.has(b)) {
      ++on_ab;
      for (auto x : t.v)
        if (x != a && x != b) ab.push_back(x);
    }
  if (on_ab == 1) ab.push_back(kOmega);
  std::sort(ab.begin(), ab.end());
  std::vector<std::int32_t> common;
  std::set_intersection(la.verts.begin(), la.verts.end(), lb.verts.begin(), lb.verts.end(), std::back_inserter(common));
  if (common != ab) return false;
  std::vector<std::uint64_t> ce;
  std::set_intersection(la.edges.begin(), la.edges.end(), lb.edges.begin(), lb.edges.end(), std::back_inserter(ce));
  return ce.empty();
}

struct Decimator2 {
  Decimator2(const Input2& i, const Options& o) : in(i), opt(o), edge_length(EdgeLengthRule::at_most(o.max_edge)) {}
  const Input2& in;
  const Options& opt;
  EdgeLengthRule edge_length;
  Stats st;
  std::vector<L2> pts;
  std::vector<Vec<2>> u;
  std::vector<std::array<std::int32_t, 3>> tris;
  std::vector<std::int32_t> lab;
  std::vector<char> alive_tri, alive_vert;
  VertexLists inc;
  long double cos2 = 0;

  bool is_material(std::int32_t l) const { return l != kOut && l != static_cast<std::int32_t>(opt.background); }

  std::vector<Tri> star(std::int32_t v) const {
    std::vector<Tri> out;
    for (auto it = inc.begin(static_cast<std::size_t>(v)); it != inc.end(static_cast<std::size_t>(v)); ++it)
      out.push_back({tris[static_cast<std::size_t>(*it)], lab[static_cast<std::size_t>(*it)]});
    return out;
  }

  // ------------------------------------------------------------ quality
  bool angles_ok(const L2& p, const L2& q, const L2& r) const {
    const L2* v[3] = {&p, &q, &r};
    for (int k = 0; k < 3; ++k) {
      const L2& o = *v[k];
      const L2& x = *v[(k + 1) % 3];
      const L2& y = *v[(k + 2) % 3];
      const std::int64_t ux = x[0] - o[0], uy = x[1] - o[1], wx = y[0] - o[0], wy = y[1] - o[1];
      const std::int64_t d = ux * wx + uy * wy;
      if (d <= 0) continue;  // angle >= 90°
      const long double dd = static_cast<long double>(d);
      const long double rhs = cos2 * static_cast<long double>(ux * ux + uy * uy) * static_cast<long double>(wx * wx + wy * wy);
      if (dd * dd > rhs) return false;
    }
    return true;
  }

  // ------------------------------------------------------------ fidelity
  std::map<std::int32_t, FaceTargets<2>> image;                  // M -> I targets per material
  std::map<std::int32_t, std::vector<std::int32_t>> image_faces;  // material -> pixel edges
  struct Entry {
    std::int32_t material, face;
    std::array<std::uint64_t, kWitnesses> w;
    std::int8_t n;
  };
  std::vector<Entry> entries;
  VertexLists entries_of;
  std::vector<char> frozen;

  static std::int32_t key_a(std::uint64_t k) { return static_cast<std::int32_t>(k >> 32); }
  static std::int32_t key_b(std::uint64_t k) { return static_cast<std::int32_t>(k & 0xffffffffu); }

  BoxPiece<2> face_piece(std::int32_t f) const {
    return BoxPiece<2>::from(in.ref->rect(in.ref->faces[static_cast<std::size_t>(f)]));
  }

  FacetTargets<2> small_targets(const std::vector<std::uint64_t>& segs) const {
    std::vector<Vec<2>> p;
    std::vector<std::array<std::int64_t, 2>> ip;
    std::vector<detail::MeshFacet<2>> facets;
    std::vector<std::int32_t> ids;
    std::unordered_map<std::int32_t, std::int32_t> local;
    auto id = [&](std::int32_t v) {
      auto [it, fresh] = local.emplace(v, static_cast<std::int32_t>(p.size()));
      if (fresh) {
        p.push_back(u[static_cast<std::size_t>(v)]);
        ip.push_back({pts[static_cast<std::size_t>(v)][0], pts[static_cast<std::size_t>(v)][1]});  // collinearity is exact on the lattice
      }
      return it->second;
    };
    for (auto k : segs) {
      ids.push_back(static_cast<std::int32_t>(facets.size()));
      facets.push_back({0, 0, {id(key_a(k)), id(key_b(k))}});
    }
    FacetTargets<2> ft;
    ft.build(facets, ids, p, ip, 0.0);
    return ft;
  }

  double centre_dist2(const BoxPiece<2>& piece, std::uint64_t k) const {
    return geom::point_segment_dist2<2>(piece.centre(), u[static_cast<std::size_t>(key_a(k))], u[static_cast<std::size_t>(key_b(k))]);
  }

  // The nearest candidates that can matter, as the shortest certifying prefix.
  bool certify_entry(std::int32_t face, std::vector<std::uint64_t> cand, Entry& e) const {
    const auto piece = face_piece(face);
    const auto rect = in.ref->rect(in.ref->faces[static_cast<std::size_t>(face)]);
    const double reach = opt.h_im + in.ref->face_diameter() + 1e-9;
    std::vector<std::pair<double, std::uint64_t>> d;
    std::sort(cand.begin(), cand.end());
    cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
    for (auto k : cand) {
      const double x = centre_dist2(piece, k);
      if (x <= reach * reach) d.emplace_back(x, k);
    }
    std::sort(d.begin(), d.end());
    if (d.size() > static_cast<std::size_t>(kWitnesses)) d.resize(kWitnesses);
    if (d.empty()) return false;
    std::vector<std::pair<BoxPiece<2>, int>> stack;
    for (std::size_t k = 1; k <= d.size(); ++k) {
      if (k == 3 && d.size() > 3) continue;  // try 1, 2, all
      std::vector<std::uint64_t> prefix;
      for (std::size_t j = 0; j < k; ++j) prefix.push_back(d[j].second);
      if (!detail::engine::certify_face<2>(rect, small_targets(prefix), detail::certify_limit(opt.h_im), 1e-3, stack)) continue;
      e.n = static_cast<std::int8_t>(k);
      for (std::size_t j = 0; j < k; ++j) e.w[j] = prefix[j];
      return true;
    }
    return false;
  }

  void add_entry_refs(std::int32_t id) {
    const auto& e = entries[static_cast<std::size_t>(id)];
    for (int k = 0; k < e.n; ++k)
      for (auto v : {key_a(e.w[static_cast<std::size_t>(k)]), key_b(e.w[static_cast<std::size_t>(k)])}) entries_of.add(static_cast<std::size_t>(v), id);
  }

  // Boundary segments of material L at vertex v (from its spokes).
  static void material_segments(std::int32_t v, const std::vector<Spoke>& sp, std::int32_t L, std::vector<std::uint64_t>& out) {
    for (const auto& s : sp)
      if (s.interface() && (s.left == L || s.right == L)) out.push_back(edge_key(v, s.w));
  }

  void setup_fidelity() {
    const auto& ref = *in.ref;
    for (std::size_t i = 0; i < ref.faces.size(); ++i) {
      const auto& f = ref.faces[i];
      for (std::int32_t l : {static_cast<std::int32_t>(f.below), static_cast<std::int32_t>(f.above)})
        if (l != static_cast<std::int32_t>(opt.background)) image_faces[l].push_back(static_cast<std::int32_t>(i));
    }
    for (const auto& [l, ids] : image_faces)
      image[l].build(ref.faces, ids, ref.grid.dims, ref.scale, &ref.grid, static_cast<Label>(l), opt.background);
    std::map<std::int32_t, std::vector<std::uint64_t>> segs;
    for (std::size_t v = 0; v < pts.size(); ++v) {
      const auto sp = spokes_of(static_cast<std::int32_t>(v), star(static_cast<std::int32_t>(v)));
      for (const auto& s : sp)
        if (s.interface() && static_cast<std::int32_t>(v) < s.w)
          for (auto l : {s.left, s.right})
            if (is_material(l)) segs[l].push_back(edge_key(static_cast<std::int32_t>(v), s.w));
    }
    entries_of.init(pts.size());
    frozen.assign(pts.size(), 0);
    for (const auto& material_faces : image_faces) {
      // Named, not structured, bindings: they are captured below (clang < 16).
      const std::int32_t l = material_faces.first;
      const auto& ids = material_faces.second;
      const auto& sl = segs[l];
      std::vector<geom::P<2>> lo(sl.size()), hi(sl.size());
      for (std::size_t k = 0; k < sl.size(); ++k) {
        const auto& a = u[static_cast<std::size_t>(key_a(sl[k]))];
        const auto& b = u[static_cast<std::size_t>(key_b(sl[k]))];
        for (int x = 0; x < 2; ++x) lo[k][x] = std::min(a[x], b[x]), hi[k][x] = std::max(a[x], b[x]);
      }
      geom::Bvh<2> bvh;
      bvh.build(lo, hi);
      std::vector<Entry> local(ids.size());
      std::vector<char> ok(ids.size(), 0);
      std::vector<std::vector<std::uint64_t>> fallback(ids.size());
      tbb::parallel_for(std::size_t(0), ids.size(), [&](std::size_t k) {
        const auto piece = face_piece(ids[k]);
        geom::P<2> qlo = piece.c[0], qhi = piece.c[1];
        for (int x = 0; x < 2; ++x) qlo[x] -= opt.h_im + 1e-9, qhi[x] += opt.h_im + 1e-9;
        std::vector<std::uint64_t> cand;
        if (!sl.empty()) bvh.overlapping(qlo, qhi, [&](std::int32_t t) { cand.push_back(sl[static_cast<std::size_t>(t)]); });
        Entry e{l, ids[k], {}, 0};
        ok[k] = certify_entry(ids[k], cand, e);
        local[k] = e;
        if (!ok[k]) fallback[k] = cand;
      });
      for (std::size_t k = 0; k < ids.size(); ++k) {
        if (!ok[k]) {
          for (auto s : fallback[k]) frozen[static_cast<std::size_t>(key_a(s))] = frozen[static_cast<std::size_t>(key_b(s))] = 1;
          continue;
        }
        entries.push_back(local[k]);
        add_entry_refs(static_cast<std::int32_t>(entries.size() - 1));
      }
    }
  }

  // ------------------------------------------------------------ outer boundary
  std::unordered_set<std::uint64_t> outer;
  std::unordered_map<std::int64_t, std::vector<std::uint64_t>> outer_grid;
  static constexpr std::int32_t kCell = 16;  // half pixels per grid cell

  template <class F>
  void cells_of(const L2& lo, const L2& hi, F&& f) const {
    for (std::int32_t y = lo[1] / kCell; y <= hi[1] / kCell; ++y)
      for (std::int32_t x = lo[0] / kCell; x <= hi[0] / kCell; ++x) f((static_cast<std::int64_t>(y) << 32) | static_cast<std::uint32_t>(x));
  }
  void outer_insert(std::uint64_t k) {
    outer.insert(k);
    const auto& p = pts[static_cast<std::size_t>(key_a(k))];
    const auto& q = pts[static_cast<std::size_t>(key_b(k))];
    cells_of({std::min(p[0], q[0]), std::min(p[1], q[1])}, {std::max(p[0], q[0]), std::max(p[1], q[1])},
             [&](std::int64_t c) { outer_grid[c].push_back(k); });
  }
  void setup_outer() {
    for (std::size_t v = 0; v < pts.size(); ++v)
      for (const auto& s : spokes_of(static_cast<std::int32_t>(v), star(static_cast<std::int32_t>(v))))
        if ((s.left == kOut || s.right == kOut) && static_cast<std::int32_t>(v) < s.w) outer_insert(edge_key(static_cast<std::int32_t>(v), s.w));
  }
  static geom::I2 i2(const L2& p) { return {p[0], p[1]}; }

  // Does the segment from corner P of triangle (P, O1, O2) towards Q enter the
  // closed triangle beyond P? (It does exactly when its direction lies in the
  // closed cone of the triangle at P.)
  static bool enters_corner(const geom::I2& P, const geom::I2& Q, const geom::I2& O1, const geom::I2& O2) {
    const int turn = geom::orient2d(P, O1, O2);
    const int s1 = geom::orient2d(P, O1, Q), s2 = geom::orient2d(P, Q, O2);
    auto ahead = [&](const geom::I2& O) {
      return geom::orient2d(P, O, Q) == 0 && (O[0] - P[0]) * (Q[0] - P[0]) + (O[1] - P[1]) * (Q[1] - P[1]) > 0;
    };
    if (turn == 0) return ahead(O1) || ahead(O2);  // a flat triangle: only along its sides
    if (turn > 0) return (s1 > 0 && s2 > 0) || ahead(O1) || ahead(O2);
    return (s1 < 0 && s2 < 0) || ahead(O1) || ahead(O2);
  }

  // Moving a (on the outer boundary between b and c) to b sweeps the triangle
  // (b, a, c): no other part of the outer boundary may enter it.
  bool sweep_clear(std::int32_t a, std::int32_t b, std::int32_t c, const std::vector<Spoke>& sa) const {
    const auto A = i2(pts[static_cast<std::size_t>(a)]), B = i2(pts[static_cast<std::size_t>(b)]), C = i2(pts[static_cast<std::size_t>(c)]);
    // Vertices around a (other than b, c) must stay out of the swept triangle.
    for (const auto& s : sa)
      if (s.w != b && s.w != c && geom::point_in_triangle_2d(i2(pts[static_cast<std::size_t>(s.w)]), A, B, C)) return false;
    L2 lo = pts[static_cast<std::size_t>(a)], hi = lo;
    for (auto v : {b, c})
      for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], pts[static_cast<std::size_t>(v)][k]), hi[k] = std::max(hi[k], pts[static_cast<std::size_t>(v)][k]);
    bool clear = true;
    std::unordered_set<std::uint64_t> seen;
    cells_of(lo, hi, [&](std::int64_t cell) {
      if (!clear) return;
      auto it = outer_grid.find(cell);
      if (it == outer_grid.end()) return;
      for (auto k : it->second) {
        if (!outer.count(k) || !seen.insert(k).second) continue;
        const std::int32_t x = key_a(k), y = key_b(k);
        if (x == a || y == a) continue;  // the two edges at a, which go
        const auto X = i2(pts[static_cast<std::size_t>(x)]), Y = i2(pts[static_cast<std::size_t>(y)]);
        const bool sx = x == b || x == c, sy = y == b || y == c;
        if (sx && sy) {
          clear = false;  // b-c is already an outer edge: it would double
          return;
        }
        if (sx || sy) {
          // An edge from a corner of the swept triangle: it must leave the
          // triangle's closed cone at that corner at once.
          const auto P = sx ? X : Y, Q = sx ? Y : X;
          if (enters_corner(P, Q, A, P == B ? C : B)) {
            clear = false;
            return;
          }
          continue;
        }
        if (geom::point_in_triangle_2d(X, A, B, C) || geom::point_in_triangle_2d(Y, A, B, C) ||
            geom::segments_2d(X, Y, A, B) || geom::segments_2d(X, Y, B, C) || geom::segments_2d(X, Y, C, A)) {
          clear = false;
          return;
        }
      }
    });
    return clear;
  }

  // After a collapse of an outer-boundary vertex, the triangles around b and
  // around every vertex of the moved triangles must turn by exactly 2π
  // (interior vertex) or by less (on the outer boundary): no fold. Lattice
  // angles are far from these values unless they are equal, so a tolerance
  // of 1e-9 decides exactly.
  bool no_fold(std::int32_t a, std::int32_t b, const std::vector<Tri>& after_b) const {
    std::vector<std::int32_t> vs{b};
    for (const auto& t : after_b)
      for (auto x : t.v)
        if (x != b) vs.push_back(x);
    std::sort(vs.begin(), vs.end());
    vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
    for (auto v : vs) {
      std::vector<Tri> tv;
      if (v == b) {
        tv = after_b;
      } else {
        for (auto t : star(v)) {
          if (t.has(a) && t.has(b)) continue;
          for (auto& x : t.v)
            if (x == a) x = b;
          tv.push_back(t);
        }
      }
      double sum = 0;
      for (const auto& t : tv) {
        int k = 0;
        while (t.v[static_cast<std::size_t>(k)] != v) ++k;
        const auto& o = u[static_cast<std::size_t>(v)];
        const auto& x = u[static_cast<std::size_t>(t.v[static_cast<std::size_t>((k + 1) % 3)])];
        const auto& y = u[static_cast<std::size_t>(t.v[static_cast<std::size_t>((k + 2) % 3)])];
        const double ux = x[0] - o[0], uy = x[1] - o[1], wx = y[0] - o[0], wy = y[1] - o[1];
        sum += std::atan2(ux * wy - uy * wx, ux * wx + uy * wy);
      }
      bool boundary = false;
      for (const auto& sp : spokes_of(v, tv)) boundary |= sp.left == kOut || sp.right == kOut;
      const double turn = 2 * std::numbers::pi;
      if (boundary ? sum >= turn - 1e-9 : std::abs(sum - turn) > 1e-9) return false;
    }
    return true;
  }

  // ------------------------------------------------------------ collapse
  struct Update {
    std::int32_t entry;
    Entry e;
  };
  std::vector<Update> updates;

  bool try_collapse(std::int32_t a, std::int32_t b) {
    ++st.attempts;
    const std::vector<Tri> ta = star(a);
    // Quality of the moved triangles first: cheapest and most selective.
    std::vector<Tri> moved;
    for (const auto& t : ta) {
      if (t.has(b)) continue;
      Tri n = t;
      for (auto& x : n.v)
        if (x == a) x = b;
      const auto& p = pts[static_cast<std::size_t>(n.v[0])];
      const auto& q = pts[static_cast<std::size_t>(n.v[1])];
      const auto& r = pts[static_cast<std::size_t>(n.v[2])];
      if (edge_length.active()) {
        const auto& pb = pts[static_cast<std::size_t>(b)];
        for (auto x : n.v)
          if (x != b && !edge_length.ok(pb, pts[static_cast<std::size_t>(x)])) {
            ++st.rejected_edge_length;
            return false;
          }
      }
      if (orient(p, q, r) <= 0 || !angles_ok(p, q, r)) {
        ++st.rejected_quality;
        return false;
      }
      moved.push_back(n);
    }
    const auto sa = spokes_of(a, ta);
    // Stratum.
    std::vector<const Spoke*> ia;
    for (const auto& s : sa)
      if (s.interface()) ia.push_back(&s);
    std::int32_t c = -1;  // a's other curve neighbour
    std::int32_t p0 = 0, p1 = 0;
    if (!ia.empty()) {
      if (ia.size() != 2 || frozen[static_cast<std::size_t>(a)]) {
        ++st.rejected_stratum;
        return false;
      }
      p0 = std::min(ia[0]->left, ia[0]->right), p1 = std::max(ia[0]->left, ia[0]->right);
      if (std::min(ia[1]->left, ia[1]->right) != p0 || std::max(ia[1]->left, ia[1]->right) != p1) {
        ++st.rejected_stratum;
        return false;
      }
      for (const auto& s : sa)
        for (auto l : {s.left, s.right})
          if (l != p0 && l != p1) {
            ++st.rejected_stratum;
            return false;
          }
      if (ia[0]->w == b)
        c = ia[1]->w;
      else if (ia[1]->w == b)
        c = ia[0]->w;
      else {
        ++st.rejected_stratum;
        return false;
      }
    }
    const std::vector<Tri> tb = star(b);
    const auto sb = spokes_of(b, tb);
    // Link conditions: the whole complex and each material region at a.
    if (!link_condition(a, b, ta, tb, [](const Tri&) { return true; })) {
      ++st.rejected_link;
      return false;
    }
    std::vector<std::int32_t> labels_a;
    for (const auto& t : ta) labels_a.push_back(t.lab);
    std::sort(labels_a.begin(), labels_a.end());
    labels_a.erase(std::unique(labels_a.begin(), labels_a.end()), labels_a.end());
    if (labels_a.size() > 1)
      for (auto L : labels_a)
        if (!link_condition(a, b, ta, tb, [L](const Tri& t) { return t.lab == L; })) {
          ++st.rejected_link;
          return false;
        }
    // The curve through a: c must not be a neighbour of b on the curve, on
    // either material's boundary or on the interface graph as a whole.
    if (c >= 0)
      for (const auto& s : sb)
        if (s.w == c && s.interface()) {
          ++st.rejected_link;
          return false;
        }
    // Interface edges after the collapse are exactly the images of those before.
    std::vector<Tri> after;
    for (const auto& t : tb)
      if (!t.has(a)) after.push_back(t);
    after.insert(after.end(), moved.begin(), moved.end());
    const auto s_after = spokes_of(b, after);
    {
      std::vector<Spoke> before, now;
      for (const auto& s : sa)
        if (s.w != b && s.interface()) before.push_back(s);
      for (const auto& s : sb)
        if (s.w != a && s.interface()) before.push_back(s);
      for (const auto& s : s_after)
        if (s.interface()) now.push_back(s);
      std::sort(before.begin(), before.end());
      std::sort(now.begin(), now.end());
      if (before != now) {
        ++st.rejected_link;
        return false;
      }
    }
    // Embedding on the outer boundary.
    const bool on_outer = c >= 0 && (p0 == kOut || p1 == kOut);
    if (on_outer && (!sweep_clear(a, b, c, sa) || !no_fold(a, b, after))) {
      ++st.rejected_embedding;
      return false;
    }
    // Fidelity h(M,I): the new segments (those from a) of every material.
    std::vector<std::pair<BoxPiece<2>, int>> box_stack;
    std::vector<std::pair<SimplexPiece<2>, int>> seg_stack;
    if (c >= 0) {
      SimplexPiece<2> piece;
      piece.c = {u[static_cast<std::size_t>(b)], u[static_cast<std::size_t>(c)]};
      for (auto L : {p0, p1}) {
        if (!is_material(L)) continue;
        auto it = image.find(L);
        if (it == image.end() || !detail::engine::certify_piece<2>(piece, it->second, detail::certify_limit(opt.h_mi), 1e-3, seg_stack)) {
          ++st.rejected_mesh_to_image;
          return false;
        }
      }
    }
    // Fidelity h(I,M): entries whose witnesses touch a.
    updates.clear();
    if (c >= 0) {
      std::vector<std::int32_t> ids(entries_of.begin(static_cast<std::size_t>(a)), entries_of.end(static_cast<std::size_t>(a)));
      std::sort(ids.begin(), ids.end());
      ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
      for (auto id : ids) {
        const Entry& e = entries[static_cast<std::size_t>(id)];
        bool touched = false;
        std::vector<std::uint64_t> cand;
        for (int k = 0; k < e.n; ++k) {
          const auto w = e.w[static_cast<std::size_t>(k)];
          if (key_a(w) == a || key_b(w) == a)
            touched = true;
          else
            cand.push_back(w);
        }
        if (!touched) continue;
        material_segments(b, s_after, e.material, cand);
        Entry ne = e;
        if (!certify_entry(e.face, cand, ne)) {
          ++st.rejected_image_to_mesh;
          return false;
        }
        updates.push_back({id, ne});
      }
    }
    // Commit (a copy of a's list: adding to b's may move the pool).
    const std::vector<std::int32_t> around(inc.begin(static_cast<std::size_t>(a)), inc.end(static_cast<std::size_t>(a)));
    for (const auto ti : around) {
      const auto t = static_cast<std::size_t>(ti);
      auto& tv = tris[t];
      if (std::find(tv.begin(), tv.end(), b) != tv.end()) {
        alive_tri[t] = 0;
        for (auto x : tv)
          if (x != a) inc.remove(static_cast<std::size_t>(x), static_cast<std::int32_t>(t));
      } else {
        for (auto& x : tv)
          if (x == a) x = b;
        inc.add(static_cast<std::size_t>(b), static_cast<std::int32_t>(t));
      }
    }
    inc.clear(static_cast<std::size_t>(a));
    alive_vert[static_cast<std::size_t>(a)] = 0;
    for (const auto& up : updates) {
      entries[static_cast<std::size_t>(up.entry)] = up.e;
      add_entry_refs(up.entry);  // may move the pool: no iterator into it is held here
    }
    if (on_outer) {
      outer.erase(edge_key(a, b));
      outer.erase(edge_key(a, c));
      outer_insert(edge_key(b, c));
    }
    ++st.accepted;
    return true;
  }

  std::vector<std::int32_t> neighbours(std::int32_t v) const {
    std::vector<std::int32_t> out;
    for (auto it = inc.begin(static_cast<std::size_t>(v)); it != inc.end(static_cast<std::size_t>(v)); ++it)
      for (auto x : tris[static_cast<std::size_t>(*it)])
        if (x != v) out.push_back(x);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  std::int64_t len2(std::int32_t x, std::int32_t y) const {
    const auto& p = pts[static_cast<std::size_t>(x)];
    const auto& q = pts[static_cast<std::size_t>(y)];
    const std::int64_t dx = p[0] - q[0], dy = p[1] - q[1];
    return dx * dx + dy * dy;
  }

  void run() {
    using Item = std::tuple<std::int64_t, std::int32_t, std::int32_t>;
    for (st.passes = 1;; ++st.passes) {
      std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
      for (std::size_t v = 0; v < pts.size(); ++v) {
        if (!alive_vert[v]) continue;
        for (auto w : neighbours(static_cast<std::int32_t>(v)))
          if (static_cast<std::int32_t>(v) < w) heap.emplace(len2(static_cast<std::int32_t>(v), w), static_cast<std::int32_t>(v), w);
      }
      const std::int64_t before = st.accepted;
      while (!heap.empty()) {
        const auto [l, x, y] = heap.top();
        heap.pop();
        if (!alive_vert[static_cast<std::size_t>(x)] || !alive_vert[static_cast<std::size_t>(y)]) continue;
        const auto nx = neighbours(x);
        if (!std::binary_search(nx.begin(), nx.end(), y)) continue;
        std::int32_t kept = -1;
        if (try_collapse(x, y))
          kept = y;
        else if (try_collapse(y, x))
          kept = x;
        if (kept < 0) continue;
        for (auto w : neighbours(kept)) heap.emplace(len2(kept, w), std::min(kept, w), std::max(kept, w));
      }
      if (opt.progress) opt.progress(std::min(0.95, 0.5 + 0.1 * st.passes));
      if (st.accepted == before) break;
    }
  }
};

}  // namespace

Stats decimate_2d(fill::LatticeTris& mesh, const Input2& input, const Options& options) {
  Decimator2 d(input, options);
  d.pts = mesh.points;
  d.tris = mesh.tris;
  const double th = (options.angle + 1e-6) * std::numbers::pi / 180.0;
  d.cos2 = static_cast<long double>(std::cos(th)) * static_cast<long double>(std::cos(th));
  d.lab.assign(mesh.labels.begin(), mesh.labels.end());
  d.u.resize(d.pts.size());
  for (std::size_t i = 0; i < d.pts.size(); ++i) d.u[i] = input.rooted->to_u(d.pts[i]);
  d.alive_tri.assign(d.tris.size(), 1);
  d.alive_vert.assign(d.pts.size(), 1);
  d.inc.init(d.pts.size());
  for (std::size_t t = 0; t < d.tris.size(); ++t)
    for (auto v : d.tris[t]) d.inc.add(static_cast<std::size_t>(v), static_cast<std::int32_t>(t));
  d.setup_fidelity();
  d.setup_outer();
  if (options.progress) options.progress(0.1);
  d.run();
  fill::LatticeTris out;
  compact_cells(d.pts, d.tris, d.alive_tri, d.lab, out.points, out.tris, out.labels);
  mesh = std::move(out);
  return d.st;
}

}  // namespace hord::decimate
