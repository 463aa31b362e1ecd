#include "decimate/link_conditions.hpp"

#include <algorithm>
#include <iterator>

namespace hord::decimate {

namespace {

template <class T>
void intersect(const std::vector<T>& a, const std::vector<T>& b, std::vector<T>& out) {
  out.clear();
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
}

// A fresh range [epoch, epoch + kEpochSpan) of mark values above every
// earlier call's (one span for every caller: a shorter step after a longer
// range would let stale marks read as fresh); the marks are reset before the
// counter could wrap.
constexpr std::uint32_t kEpochSpan = 32;
std::uint32_t next_epoch(LinkScratch& w) {
  if (w.epoch > 0xffffffffu - 2 * kEpochSpan) std::fill(w.mark.begin(), w.mark.end(), 0), w.epoch = 0;
  w.epoch += kEpochSpan;
  return w.epoch;
}

}  // namespace

// Lk(a) ∩ Lk(b) = Lk(ab) in K* = K plus a vertex omega coned over the
// boundary faces. Lk(ab) is always contained in both links, so it suffices to
// count: the common vertices and edges must be exactly as many as Lk(ab)'s,
// and the links may share no triangle. Lk(b) is read off b's star as it is:
// its vertices are marked (and those on b's boundary, the ends of its edges
// to omega, marked as such), its edges are b's faces, sorted by (x, y), and
// its triangles b's tetrahedra. Lk(a) is scanned against them; its vertex
// sets are counted through marks, never sorted.
bool tet_link_ok(const State& s, const Star& a, const Star& b, LinkScratch& w) {
  const std::size_t n = s.pts.size();
  if (w.mark.size() != n) w.mark.assign(n, 0), w.epoch = 0;
  // A vertex of Lk(b) holds ep plus flags: on b's boundary, and seen in each
  // of the three vertex sets counted below (all of them within Lk(b)).
  enum : std::uint32_t { kBoundary = 1, kSeenAB = 2, kSeenCommon = 4, kSeenOmega = 8, kFlags = 16 };
  const std::uint32_t ep = next_epoch(w);
  auto marked = [&](std::int32_t x) { return w.mark[static_cast<std::size_t>(x)] - ep < kFlags; };
  auto on_b_boundary = [&](std::int32_t x) { return marked(x) && (w.mark[static_cast<std::size_t>(x)] & kBoundary); };
  // True the first time a marked vertex is seen in set `flag`.
  auto first = [&](std::int32_t x, std::uint32_t flag) {
    auto& m = w.mark[static_cast<std::size_t>(x)];
    if (m & flag) return false;
    m |= flag;
    return true;
  };
  // Lk(b): vertices (marked), boundary vertices (flagged).
  bool b_boundary = false;
  for (auto t : b.tets)
    for (auto x : s.tets[static_cast<std::size_t>(t)])
      if (x != b.v) w.mark[static_cast<std::size_t>(x)] = ep;
  for (const auto& f : b.faces)
    if (f.l1 == kOutside) {
      b_boundary = true;
      w.mark[static_cast<std::size_t>(f.x)] |= kBoundary;
      w.mark[static_cast<std::size_t>(f.y)] |= kBoundary;
    }
  // b's face (b, x, y), or null: Lk(b)'s edge (x, y).
  auto b_face = [&](std::int32_t x, std::int32_t y) { return find_face(b, x, y); };
  // Lk(ab): the edge opposite ab in each tetrahedron on ab (one each, all
  // distinct); (third, omega) for each boundary face on ab.
  std::size_t ab_edges = 0, ab_thirds = 0, ab_vertices = 0;
  bool ab_boundary = false, a_boundary = false;
  for (auto t : a.tets) {
    if (!s.has(t, b.v)) continue;
    const auto o = off_edge(s.tets[static_cast<std::size_t>(t)], a.v, b.v);
    ab_vertices += first(o[0], kSeenAB);
    ab_vertices += first(o[1], kSeenAB);
    ++ab_edges;
  }
  for (const auto& f : a.faces)
    if (f.l1 == kOutside) {
      a_boundary = true;
      if (f.x == b.v || f.y == b.v) {
        ab_vertices += first(f.x == b.v ? f.y : f.x, kSeenAB);
        ab_boundary = true;
        ++ab_thirds;
      }
    }
  ab_vertices += ab_boundary ? 1 : 0;
  ab_edges += ab_thirds;
  // Common vertices of the links (a and b excluded), omega included.
  std::size_t common_vertices = (a_boundary && b_boundary) ? 1 : 0;
  for (auto t : a.tets)
    for (auto x : s.tets[static_cast<std::size_t>(t)])
      if (x != a.v && x != b.v && marked(x)) common_vertices += first(x, kSeenCommon);
  if (common_vertices != ab_vertices) return false;
  // Common edges (none through a or b): (x, y) in both, and (x, omega) for
  // each x on both boundaries.
  std::size_t common_edges = 0;
  for (const auto& f : a.faces) {
    if (f.x != b.v && f.y != b.v && marked(f.x) && marked(f.y) && b_face(f.x, f.y)) ++common_edges;
    if (f.l1 == kOutside)
      for (auto x : {f.x, f.y})
        if (x != b.v && on_b_boundary(x) && first(x, kSeenOmega)) ++common_edges;
  }
  if (common_edges != ab_edges) return false;
  // No common triangle: a face opposite a that is also opposite b, or a
  // boundary face (a, x, y) with (b, x, y) a boundary face too.
  for (auto t : a.tets) {
    if (s.has(t, b.v)) continue;
    std::array<std::int32_t, 3> o{};
    int k = 0;
    bool all = true;
    for (auto x : s.tets[static_cast<std::size_t>(t)])
      if (x != a.v) o[static_cast<std::size_t>(k++)] = x, all &= marked(x);
    if (!all) continue;
    for (auto tb : b.tets)
      if (s.has(tb, o[0]) && s.has(tb, o[1]) && s.has(tb, o[2])) return false;
  }
  for (const auto& f : a.faces)
    if (f.l1 == kOutside && f.x != b.v && f.y != b.v) {
      const Face* g = b_face(f.x, f.y);
      if (g && g->l1 == kOutside) return false;
    }
  return true;
}

// The link condition in S* (S: the faces selected by `in`, omega coned over
// S's boundary edges). Lk_S(v): the ends of v's S triangles, the edges
// opposite v, and (x, omega) with omega for each edge (v, x) in one S
// triangle only (on S's boundary). Lk(ab) (the thirds of the S triangles on
// ab, omega if there is one) lies in both links, so the vertex condition is a
// count; the links may share no edge off a and b. Counted on the marks: per
// vertex how often it ends an S triangle around b and around a (0, 1, 2 or
// more), nothing sorted but the selection of b's S triangles (b's faces are).
bool surface_link_ok(const Star& a, const Star& b, const std::function<bool(const Face&)>& in, LinkScratch& w) {
  auto& fa = w.fa;  // a's S triangles (a, x, y) as (x, y)
  auto& fb = w.fb;  // b's, in the order of b's faces: sorted
  fa.clear(), fb.clear();
  std::int32_t top = std::max(a.v, b.v);
  for (const auto& f : a.faces)
    if (in(f)) fa.push_back({f.x, f.y}), top = std::max(top, f.y);
  for (const auto& f : b.faces)
    if (in(f)) fb.push_back({f.x, f.y}), top = std::max(top, f.y);
  if (w.mark.size() <= static_cast<std::size_t>(top)) w.mark.resize(static_cast<std::size_t>(top) + 1, 0);
  // A mark is ep plus flags in [0, 32): bits 0-1 the count around b, bits
  // 2-3 around a (both saturating at 2), bit 4 seen in the last pass.
  enum : std::uint32_t { kA = 4, kSeen = 16, kSpan = kEpochSpan };
  const std::uint32_t ep = next_epoch(w);
  auto flags = [&](std::int32_t v) -> std::uint32_t {
    const std::uint32_t f = w.mark[static_cast<std::size_t>(v)] - ep;
    return f < kSpan ? f : 0;
  };
  auto set = [&](std::int32_t v, std::uint32_t f) { w.mark[static_cast<std::size_t>(v)] = ep + f; };
  bool omega_b = false, omega_a = false;
  for (const auto& [x, y] : fb)
    for (auto v : {x, y})
      if (const std::uint32_t f = flags(v); (f & 3u) < 2) set(v, f + 1);
  for (const auto& [x, y] : fb)
    for (auto v : {x, y}) omega_b |= (flags(v) & 3u) == 1;
  std::size_t n = 0;  // S triangles on ab
  for (const auto& [x, y] : fa) {
    n += x == b.v || y == b.v;
    for (auto v : {x, y})
      if (const std::uint32_t f = flags(v); ((f >> 2) & 3u) < 2) set(v, f + kA);
  }
  // Common vertices off a and b (omega counted apart), and common edges
  // (x, omega): x ends one S triangle around a and one around b.
  std::size_t common = 0;
  for (const auto& [x, y] : fa)
    for (auto v : {x, y}) {
      const std::uint32_t f = flags(v);
      if (f & kSeen) continue;
      set(v, f | kSeen);
      const std::uint32_t ca = (f >> 2) & 3u, cb = f & 3u;
      omega_a |= ca == 1;
      if (v == a.v || v == b.v) continue;
      if (cb >= 1) ++common;
      if (ca == 1 && cb == 1) return false;
    }
  const std::size_t ab_vertices = n + (n == 1 ? 1 : 0);
  if (common + (omega_a && omega_b ? 1 : 0) != ab_vertices) return false;
  // Common edges (x, y) off a and b: an S triangle (a, x, y) and (b, x, y).
  for (const auto& e : fa)
    if (e.first != b.v && e.second != b.v && std::binary_search(fb.begin(), fb.end(), e)) return false;
  return true;
}

bool region_link_ok(const State& s, const Star& a, const Star& b, std::int32_t label, LinkScratch& w) {
  // Inside the sub-complex, a face seen by one of its tetrahedra only is on
  // its boundary. Its faces are the star's with a side labelled `label`, in
  // the same (sorted) order: filtered, not rebuilt.
  auto sub = [&](const Star& st, Star& out) {
    out.v = st.v;
    out.tets.clear();
    for (auto t : st.tets)
      if (s.lab[static_cast<std::size_t>(t)] == label) out.tets.push_back(t);
    out.faces.clear();
    for (const auto& f : st.faces)
      if (f.l0 == label || f.l1 == label)
        out.faces.push_back({f.x, f.y, label, f.l0 == label && f.l1 == label ? label : kOutside, f.l0 == label ? f.t0 : -1});
  };
  sub(a, w.sa);
  sub(b, w.sb);
  return tet_link_ok(s, w.sa, w.sb, w);
}

bool interfaces_stay_apart(const State& s, const Star& a, const Star& b) {
  // Across the two faces of a vanishing tetrahedron off ab, one side must
  // carry the tetrahedron's own label.
  for (auto t : a.tets) {
    const auto& c = s.tets[static_cast<std::size_t>(t)];
    if (!s.has(t, b.v)) continue;
    const auto o = off_edge(c, a.v, b.v);
    const std::int32_t l = s.lab[static_cast<std::size_t>(t)];
    auto across = [&](const Star& st) {
      const Key2 e = k2(o[0], o[1]);
      for (const auto& f : st.faces)
        if (f.x == e.first && f.y == e.second) return f.l0 == l ? f.l1 : f.l0;
      return kOutside;
    };
    if (across(a) != l && across(b) != l) return false;
  }
  return true;
}

bool junction_curve_ok(const State& s, const Star& a, const Star& b, const Stratum& sa) {
  auto curve = [&](const Star& st) {
    std::vector<std::int32_t> nb;
    for (const auto& f : st.faces) nb.push_back(f.x), nb.push_back(f.y);
    sort_unique(nb);
    std::vector<std::int32_t> out;
    for (auto x : nb)
      if (labels_around_edge(s, x, st) == sa.mats) out.push_back(x);
    return out;
  };
  const auto ca = curve(a), cb = curve(b);
  std::vector<std::int32_t> both;
  intersect(ca, cb, both);
  for (auto x : both)
    if (x != a.v && x != b.v) return false;
  return true;
}

bool boundary_links_ok(const State& s, const Star& a, const Star& b, const Stratum& sa, LinkScratch& w) {
  // With two materials around a and none other on any interface face around
  // b, the pair's interface, A's boundary and B's boundary are the same
  // complex here: one surface link condition covers the three.
  bool only_pair = sa.mats.size() == 2;
  if (only_pair)
    for (const auto& f : b.faces)
      if (f.l0 != f.l1 && !((f.l0 == sa.mats[0] && f.l1 == sa.mats[1]) || (f.l0 == sa.mats[1] && f.l1 == sa.mats[0]))) {
        only_pair = false;
        break;
      }
  for (std::size_t i = 0; i < sa.mats.size(); ++i)
    for (std::size_t j = i + 1; j < sa.mats.size(); ++j) {
      const Key2 pr{sa.mats[i], sa.mats[j]};
      if (!surface_link_ok(a, b, [&](const Face& f) { return f.l0 != f.l1 && k2(f.l0, f.l1) == pr; }, w)) return false;
    }
  // Each material's region and its whole boundary complex keep their topology too.
  for (auto L : sa.mats) {
    if (L == kOutside) continue;
    if (!region_link_ok(s, a, b, L, w)) return false;
    if (!only_pair && !surface_link_ok(a, b, [&](const Face& f) { return f.l0 != f.l1 && (f.l0 == L || f.l1 == L); }, w))
      return false;
  }
  if (!interfaces_stay_apart(s, a, b)) return false;
  return sa.kind != kJunction || junction_curve_ok(s, a, b, sa);
}

}  // namespace hord::decimate
