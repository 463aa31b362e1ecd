#include "decimate/embedding.hpp"

#include <tbb/parallel_for.h>

#include <cmath>
#include <numbers>

#include "geometry/distance.hpp"
#include "geometry/intersect.hpp"
#include "geometry/predicates.hpp"

namespace hord::decimate {

namespace {
geom::I3 i3(const L3& p) { return {p[0], p[1], p[2]}; }
}  // namespace

namespace {
// Sign of orient3d on lattice points: in int64 when the differences are
// below 2^19 (every product below 2^60), else exactly in 128 bits.
int orient_sign(const L3& a, const L3& b, const L3& c, const L3& d) {
  std::int64_t u[3], v[3], w[3];
  bool small = true;
  for (int k = 0; k < 3; ++k) {
    u[k] = b[k] - a[k], v[k] = c[k] - a[k], w[k] = d[k] - a[k];
    small &= std::abs(u[k]) < (1 << 19) && std::abs(v[k]) < (1 << 19) && std::abs(w[k]) < (1 << 19);
  }
  if (!small) return geom::orient3d(i3(a), i3(b), i3(c), i3(d));
  const std::int64_t det = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
  return (det > 0) - (det < 0);
}

// Do the vertices of o other than `shared` lie strictly on one side of t's
// plane? Then o meets t at most in the shared vertex.
bool strictly_one_side(const State& s, const TriKey& t, const TriKey& o, std::int32_t shared) {
  const auto& A = s.pts[static_cast<std::size_t>(t.a)];
  const auto& B = s.pts[static_cast<std::size_t>(t.b)];
  const auto& C = s.pts[static_cast<std::size_t>(t.c)];
  int side = 0;
  for (auto v : {o.a, o.b, o.c}) {
    if (v == shared) continue;
    const int sg = orient_sign(A, B, C, s.pts[static_cast<std::size_t>(v)]);
    if (sg == 0 || (side != 0 && sg != side)) return false;
    side = sg;
  }
  return true;
}

// The lattice box of triangle t.
void box_of(const State& s, const TriKey& t, L3& lo, L3& hi) {
  lo = hi = s.pts[static_cast<std::size_t>(t.a)];
  for (auto v : {t.b, t.c})
    for (int k = 0; k < 3; ++k)
      lo[k] = std::min(lo[k], s.pts[static_cast<std::size_t>(v)][k]), hi[k] = std::max(hi[k], s.pts[static_cast<std::size_t>(v)][k]);
}
}  // namespace

L3 OuterBoundary::cell_origin(std::size_t c) const {
  const std::size_t n = static_cast<std::size_t>(per_axis_);
  return {static_cast<std::int32_t>(c % n) * cell_, static_cast<std::int32_t>((c / n) % n) * cell_, static_cast<std::int32_t>(c / (n * n)) * cell_};
}

template <class F>
void OuterBoundary::for_cells(const State& s, const TriKey& t, F&& f) const {
  L3 lo, hi;
  box_of(s, t, lo, hi);
  for (std::int32_t z = lo[2] / cell_; z <= hi[2] / cell_; ++z)
    for (std::int32_t y = lo[1] / cell_; y <= hi[1] / cell_; ++y)
      for (std::int32_t x = lo[0] / cell_; x <= hi[0] / cell_; ++x)
        f(static_cast<std::size_t>(x) + static_cast<std::size_t>(per_axis_) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(per_axis_) * static_cast<std::size_t>(z)));
}

void OuterBoundary::build(const State& s, const std::vector<LabelledFace>& faces, int root_level, std::int32_t cell) {
  cell_ = cell;
  per_axis_ = std::max<std::int32_t>(1, ((std::int32_t(2) << root_level) + cell_) / cell_);
  const std::size_t ncells = static_cast<std::size_t>(per_axis_) * static_cast<std::size_t>(per_axis_) * static_cast<std::size_t>(per_axis_);
  // The outer faces in the order of their lowest vertex (the lists are as a
  // sequential build's), in lists sized exactly (no doubling while filled).
  std::vector<std::int32_t> sizes(ncells, 0);
  for (const auto& f : faces)
    if (f.l1 == kOutside) for_cells(s, f.t, [&](std::size_t k) { sizes[k] += kRecord; });
  cells_.init(sizes);
  for (const auto& f : faces)
    if (f.l1 == kOutside) insert(s, f.t);
}

// A face's box inside cell c, packed in 27 bits: per axis the box clamped
// to the cell, relative to the cell's low corner (4 bits each for lo and hi,
// cells are at most 8 half voxels), and whether the box reaches below the cell.
std::int32_t OuterBoundary::pack_box(const L3& lo, const L3& hi, std::size_t c) const {
  const L3 o = cell_origin(c);
  std::uint32_t bits = 0;
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t l = static_cast<std::uint32_t>(std::clamp(lo[k] - o[k], 0, cell_));
    const std::uint32_t h = static_cast<std::uint32_t>(std::clamp(hi[k] - o[k], 0, cell_));
    const std::uint32_t below = lo[k] < o[k] ? 1u : 0u;
    bits |= (l | h << 4 | below << 8) << (9 * k);
  }
  return static_cast<std::int32_t>(bits);
}

void OuterBoundary::insert(const State& s, const TriKey& t, std::vector<std::size_t>* cells) {
  L3 lo, hi;
  box_of(s, t, lo, hi);
  for_cells(s, t, [&](std::size_t c) {
    for (auto x : {t.a, t.b, t.c, pack_box(lo, hi, c)}) cells_.add(c, x);
    if (cells) cells->push_back(c);
  });
}

void OuterBoundary::erase(const State& s, const TriKey& t) {
  for_cells(s, t, [&](std::size_t c) {
    const std::int32_t* it = cells_.begin(c);
    const std::int32_t* end = cells_.end(c);
    for (; it + kRecord <= end; it += kRecord)
      if (it[0] == t.a && it[1] == t.b && it[2] == t.c) {
        cells_.erase_record(c, static_cast<std::size_t>(it - cells_.begin(c)), kRecord);
        end = cells_.end(c);
        it -= kRecord;  // the last record moved here
      }
  });
}

void OuterBoundary::update_for_collapse(const State& s, const Star& sa, std::int32_t b, const Region& r) {
  const std::int32_t a = sa.v;
  for (const auto& f : sa.faces) {
    if (f.l1 != kOutside) continue;
    erase(s, tri_key(a, f.x, f.y));
    if (f.x == b || f.y == b) continue;
    const TriKey n = tri_key(b, f.x, f.y);
    if (s.has(f.t0, b) && is_outer(s, n, r) == Tri::yes)
      erase(s, n);
    else
      insert(s, n);
  }
}

std::vector<TriKey> OuterBoundary::records() const {
  std::vector<TriKey> out;
  for (std::size_t c = 0; c < cells_.keys(); ++c)
    for (const std::int32_t* it = cells_.begin(c); it + kRecord <= cells_.end(c); it += kRecord) out.push_back({it[0], it[1], it[2]});
  sort_unique(out);
  return out;
}

Tri OuterBoundary::is_outer(const State& s, const TriKey& t, const Region& r) const {
  std::int32_t v = -1;
  for (auto x : {t.a, t.b, t.c})
    if (r.contains(s.pts[static_cast<std::size_t>(x)])) {
      v = x;
      break;
    }
  if (v < 0) return Tri::unknown;
  int holders = 0;
  for (const std::int32_t* p = s.inc.begin(static_cast<std::size_t>(v)); p != s.inc.end(static_cast<std::size_t>(v)); ++p)
    if (s.alive[static_cast<std::size_t>(*p)] && s.has(*p, t.a) && s.has(*p, t.b) && s.has(*p, t.c)) ++holders;
  return holders == 1 ? Tri::yes : Tri::no;
}

Tri OuterBoundary::clash(const State& s, const TriKey& t, std::int32_t dying, const Region& r) const {
  Tri out = Tri::no;
  auto P = [&](std::int32_t v) { return i3(s.pts[static_cast<std::size_t>(v)]); };
  L3 tlo, thi;
  box_of(s, t, tlo, thi);
  for_cells(s, t, [&](std::size_t c) {
    if (out == Tri::yes) return;
    // t's box relative to the cell's low corner.
    const L3 o3 = cell_origin(c);
    std::int32_t rlo[3], rhi[3];
    bool t_below[3];
    for (int k = 0; k < 3; ++k) rlo[k] = tlo[k] - o3[k], rhi[k] = thi[k] - o3[k], t_below[k] = rlo[k] < 0;
    const std::int32_t* it = cells_.begin(c);
    const std::int32_t* end = cells_.end(c);
    for (; it + kRecord <= end; it += kRecord) {
      // Boxes first (o's is stored with it: no gathering of far points). The
      // clamped boxes overlap inside the cell iff the true ones do; the pair is
      // tested once, in the cell holding the low corner of the overlap: not
      // here if, along some axis, both boxes reach below the cell.
      const std::uint32_t bits = static_cast<std::uint32_t>(it[3]);
      bool skip = false;
      for (int k = 0; k < 3 && !skip; ++k) {
        const std::uint32_t f = bits >> (9 * k);
        const std::int32_t l = static_cast<std::int32_t>(f & 15u), h = static_cast<std::int32_t>((f >> 4) & 15u);
        skip = h < rlo[k] || l > rhi[k] || (t_below[k] && (f >> 8 & 1u));
      }
      if (skip) continue;
      const TriKey o{it[0], it[1], it[2]};
      if (o.a == dying || o.b == dying || o.c == dying) continue;
      const std::array<std::int32_t, 3> tv{t.a, t.b, t.c}, ov{o.a, o.b, o.c};
      int shared = 0;
      std::int32_t sv = -1;
      for (auto x : tv)
        for (auto y : ov)
          if (x == y) ++shared, sv = x;
      if (shared >= 2) continue;  // along an edge: the fold check covers it
      // Separating planes first (exact, cheap): o's vertices other than the
      // shared one strictly on one side of t's plane, or t's of o's.
      if (strictly_one_side(s, t, o, sv) || strictly_one_side(s, o, t, sv)) continue;
      bool meet;
      if (shared == 1) {
        std::array<geom::I3, 3> A, B;
        A[0] = B[0] = P(sv);
        int i = 1, j = 1;
        for (auto x : tv)
          if (x != sv) A[static_cast<std::size_t>(i++)] = P(x);
        for (auto y : ov)
          if (y != sv) B[static_cast<std::size_t>(j++)] = P(y);
        meet = geom::triangles_meet_beyond_vertex(A, B);
      } else {
        meet = geom::triangles_intersect({P(t.a), P(t.b), P(t.c)}, {P(o.a), P(o.b), P(o.c)});
      }
      if (!meet) continue;
      // Only then: is o still on the outer boundary (a face can be stale if the
      // mesh was edited without update_for_collapse, as tests do)?
      const Tri live = is_outer(s, o, r);
      if (live == Tri::yes) {
        out = Tri::yes;
        return;
      }
      if (live == Tri::unknown) out = Tri::unknown;
    }
  });
  return out;
}

namespace {
// The tetrahedra around edge (p, q) after the collapse a -> b, as the pairs of
// their vertices off the edge: every one holds the end that is not b (neither
// end is a), so that end's list has them all, once; those holding a are moved
// to b, those holding a and b die.
void pairs_around(const State& s, std::int32_t a, std::int32_t b, std::int32_t p, std::int32_t q,
                  std::vector<std::array<std::int32_t, 2>>& out) {
  out.clear();
  const std::int32_t w = p == b ? q : p;
  for (const std::int32_t* it = s.inc.begin(static_cast<std::size_t>(w)); it != s.inc.end(static_cast<std::size_t>(w)); ++it) {
    const std::int32_t t = *it;
    if (!s.alive[static_cast<std::size_t>(t)]) continue;
    std::array<std::int32_t, 4> c = s.tets[static_cast<std::size_t>(t)];
    bool has_a = false, has_b = false;
    for (auto v : c) has_a |= v == a, has_b |= v == b;
    if (has_a && has_b) continue;
    for (auto& v : c)
      if (v == a) v = b;
    if (std::find(c.begin(), c.end(), p) == c.end() || std::find(c.begin(), c.end(), q) == c.end()) continue;
    std::array<std::int32_t, 2> o{};
    int k = 0;
    for (auto v : c)
      if (v != p && v != q) o[static_cast<std::size_t>(k++)] = v;
    out.push_back(o);
  }
}

// The total dihedral angle around (p, q) of the tetrahedra `pairs`, in
// floating point, for irregular stars (see no_fold).
double angle_sum(const State& s, std::int32_t p, std::int32_t q, const std::vector<std::array<std::int32_t, 2>>& pairs) {
  const auto P = s.u(p);
  const auto Q = s.u(q);
  const auto e = geom::sub<3>(Q, P);
  auto perp = [&](std::int32_t v) {
    auto x = geom::sub<3>(s.u(v), P);
    const double f = geom::dot<3>(x, e) / geom::dot<3>(e, e);
    for (int d = 0; d < 3; ++d) x[d] -= f * e[d];
    return x;
  };
  double sum = 0;
  for (const auto& o : pairs) {
    const auto w0 = perp(o[0]), w1 = perp(o[1]);
    const auto cr = geom::cross(w0, w1);
    sum += std::atan2(std::sqrt(geom::dot<3>(cr, cr)), geom::dot<3>(w0, w1));
  }
  return sum;
}
}  // namespace

bool same_direction_around(const L3& p, const L3& q, const L3& x, const L3& y) {
  if (orient_sign(p, q, x, y) != 0) return false;
  // Coplanar with the edge: the same side iff the components perpendicular
  // to the edge point the same way, (x.y)(e.e) - (x.e)(y.e) > 0 (exact).
  geom::i128 xe = 0, ye = 0, xy = 0, ee = 0;
  for (int k = 0; k < 3; ++k) {
    const geom::i128 ek = q[k] - p[k], xk = x[k] - p[k], yk = y[k] - p[k];
    xe += xk * ek, ye += yk * ek, xy += xk * yk, ee += ek * ek;
  }
  return xy * ee - xe * ye > 0;
}

bool in_sector_around(const L3& p, const L3& q, const L3& x, const L3& y, const L3& r) {
  const int xr = orient_sign(p, q, x, r);
  if (xr == 0) return same_direction_around(p, q, x, r);
  return xr > 0 && orient_sign(p, q, r, y) > 0;
}

bool no_fold(const State& s, std::int32_t a, std::int32_t b, const Star& sa) {
  // The edges of the moved tetrahedra, after the collapse.
  thread_local std::vector<std::pair<std::int32_t, std::int32_t>> edges;
  edges.clear();
  for (auto t : sa.tets) {
    std::array<std::int32_t, 4> c = s.tets[static_cast<std::size_t>(t)];
    if (s.has(t, b)) continue;  // it dies
    for (auto& v : c)
      if (v == a) v = b;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const std::int32_t x = c[static_cast<std::size_t>(i)], y = c[static_cast<std::size_t>(j)];
        edges.emplace_back(std::min(x, y), std::max(x, y));
      }
  }
  sort_unique(edges);
  // An edge (x, y) off b turns as before when the face (a, x, y) is inner: a
  // starts one of its sectors and ends another, the two become b's, each
  // positively oriented of angle in (0, π) (the quality rule), so their sum,
  // in (0, 2π) and the same modulo 2π, is the same (when b was beside a, the
  // sector a b dies and the same holds of the merged one). The mesh turned
  // correctly before, so only edges at b and edges of a's outer faces change.
  auto outer_face_of_a = [&](std::int32_t x, std::int32_t y) {
    const Face* f = find_face(sa, x, y);
    return !f || f->l1 == kOutside;
  };
  thread_local std::vector<std::array<std::int32_t, 2>> pairs;
  thread_local std::vector<std::array<std::int32_t, 3>> seen;  // vertex, times as a sector's start, as its end
  for (const auto& [p, q] : edges) {
    if (p != b && q != b && !outer_face_of_a(p, q)) continue;
    pairs_around(s, a, b, p, q, pairs);
    const L3 &P = s.pts[static_cast<std::size_t>(p)], &Q = s.pts[static_cast<std::size_t>(q)];
    auto pt = [&](std::int32_t v) -> const L3& { return s.pts[static_cast<std::size_t>(v)]; };
    // Each tetrahedron is a sector around the edge, from x to y counterclockwise
    // (about q - p), of angle in (0, π). In a regular star the sectors chain
    // (every vertex starts one sector and ends another, except the two ends of
    // an open fan), and the turn is decided exactly: a closed chain turns by
    // k·2π where k is how often it covers any one direction; an open fan from
    // x0 to yn turns by less than 2π iff it covers x0 once and yn is not x0's
    // direction. Half-open sectors [x, y) count each direction once per turn.
    bool regular = true;
    seen.clear();
    auto count = [&](std::int32_t v, int slot) {
      for (auto& e : seen)
        if (e[0] == v) return void(++e[static_cast<std::size_t>(slot)]);
      seen.push_back({v, slot == 1, slot == 2});
    };
    for (auto& o : pairs) {
      const int d = orient_sign(P, Q, pt(o[0]), pt(o[1]));
      if (d == 0) regular = false;  // flat: not a sector
      if (d < 0) std::swap(o[0], o[1]);
      count(o[0], 1), count(o[1], 2);
    }
    std::int32_t start = -1, end = -1;
    int ends = 0;
    for (const auto& e : seen) {
      if (e[1] > 1 || e[2] > 1) regular = false;
      if (e[1] + e[2] == 1) ++ends, (e[1] ? start : end) = e[0];
    }
    if (ends != 0 && ends != 2) regular = false;
    if (ends == 2 && (start < 0 || end < 0)) regular = false;
    if (!regular) {
      // Irregular (a face in three tetrahedra, two fans around one edge): the
      // total angle, as the rule states it, in floating point.
      const bool interior = seen.size() == pairs.size();  // as many distinct faces as tetrahedra: closed
      const double sum = angle_sum(s, p, q, pairs), two_pi = 2 * std::numbers::pi;
      if (interior ? std::abs(sum - two_pi) > 1e-6 : sum > two_pi - 1e-9) return false;
      continue;
    }
    const std::int32_t r = ends == 0 ? pairs.front()[0] : start;
    int covered = 0;
    for (const auto& o : pairs) covered += in_sector_around(P, Q, pt(o[0]), pt(o[1]), pt(r));
    if (covered != 1) return false;
    if (ends == 2 && same_direction_around(P, Q, pt(start), pt(end))) return false;  // exactly 2π, not closed
  }
  return true;
}

}  // namespace hord::decimate
