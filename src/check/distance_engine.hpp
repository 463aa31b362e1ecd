// The distance engine behind fidelity: bounds of max over a piece of the
// distance to a target set, by branch and bound with convex candidates (see
// hausdorff.hpp). Shared by `hord check` (values) and the mesher (decisions).
#pragma once
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <unordered_set>

#include "check/boundary_elements.hpp"
#include "check/fidelity_reference.hpp"
#include "geometry/bvh.hpp"
#include "geometry/distance.hpp"
#include "geometry/predicates.hpp"
#include "hord/check.hpp"

namespace hord::detail::engine {

using geom::BoxFace;
using geom::Bvh;
template <int D>
using P = geom::P<D>;

constexpr int kMaxDepth = 40;

// Largest value seen, shared by all threads (for pruning), plus where it was.
struct Lower {
  std::atomic<double> value{0.0};
  void raise(double v) {
    double cur = value.load(std::memory_order_relaxed);
    while (v > cur && !value.compare_exchange_weak(cur, v, std::memory_order_relaxed)) {
    }
  }
  double get() const { return value.load(std::memory_order_relaxed); }
};

template <int D>
struct Best {
  double d = -1;
  P<D> where{};
  // The largest value, and of equal ones the lowest point: the same answer
  // whichever thread saw which point.
  void offer(double v, const P<D>& q) {
    if (v > d || (v == d && q < where)) d = v, where = q;
  }
};

// ---------------------------------------------------------------- targets

// I_L: voxel faces of one material, as a target set.
template <int D>
struct FaceTargets {
  // Face k: its normal axis and its cell (a face's rectangle is computed from
  // them, rect_of: the same doubles as a stored copy, which took four fifths
  // of a target's bytes).
  std::vector<std::int8_t> axis;
  std::vector<std::array<std::int32_t, D>> pos;  // cells fit in 32 bits (13 B per face instead of 28)
  std::unordered_set<std::uint64_t> members;  // without a grid: the faces, by key
  IVec<D> pdims{};
  Vec<D> scale{};
  Bvh<D> bvh;
  // With a grid, membership is read from its labels: face (a, p) belongs to
  // material `label` when the cells on its two sides differ and one is it.
  const IsoGrid<D>* grid = nullptr;
  Label label = 0, background = 0;

  bool member(int a, const IVec<D>& p) const {
    if (!grid) return members.count(key(a, p)) > 0;
    IVec<D> q = p;
    q[a] -= 1;
    const Label lo = grid->at_or(q, background), hi = grid->at_or(p, background);
    return lo != hi && (lo == label || hi == label);
  }

  std::uint64_t key(int a, const IVec<D>& p) const {
    std::uint64_t k = 0;
    for (int b = D - 1; b >= 0; --b) k = k * static_cast<std::uint64_t>(pdims[b]) + static_cast<std::uint64_t>(p[b]);
    return k * D + static_cast<std::uint64_t>(a);
  }

  // The faces `ids` of `faces`; `g` (with the material and the background)
  // answers membership without a hash set of the faces.
  void build(const std::vector<ImageFace<D>>& faces, const std::vector<std::int32_t>& ids, const IVec<D>& grid_dims,
             const Vec<D>& sc, const IsoGrid<D>* g = nullptr, Label material = 0, Label bg = 0) {
    scale = sc;
    grid = g, label = material, background = bg;
    for (int a = 0; a < D; ++a) pdims[a] = grid_dims[a] + 2;  // p[a] in [0, dims[a]]
    axis.resize(ids.size());
    pos.resize(ids.size());
    if (!grid) members.reserve(ids.size() * 2);
    std::vector<P<D>> lo(ids.size()), hi(ids.size());
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const auto& f = faces[static_cast<std::size_t>(ids[k])];
      axis[k] = static_cast<std::int8_t>(f.axis);
      for (int a = 0; a < D; ++a) pos[k][static_cast<std::size_t>(a)] = static_cast<std::int32_t>(f.p[a]);
      const BoxFace<D> r = rect_of(k);
      lo[k] = r.lo;
      hi[k] = r.hi;
      if (!grid) members.insert(key(f.axis, f.p));
    }
    bvh.build(lo, hi);
  }

  // The rectangle covering the faces normal to `a` at p[a] over cells p0..p1 (inclusive).
  BoxFace<D> rect(int a, const IVec<D>& p0, const IVec<D>& p1) const {
    BoxFace<D> r;
    r.axis = a;
    r.c = static_cast<double>(p0[a]) * scale[a];
    for (int b = 0; b < D; ++b) {
      if (b == a) {
        r.lo[b] = r.hi[b] = r.c;
      } else {
        r.lo[b] = static_cast<double>(p0[b]) * scale[b];
        r.hi[b] = static_cast<double>(p1[b] + 1) * scale[b];
      }
    }
    return r;
  }

  std::size_t size() const { return axis.size(); }
  IVec<D> cell_of(std::size_t k) const {
    IVec<D> p{};
    for (int a = 0; a < D; ++a) p[a] = pos[k][static_cast<std::size_t>(a)];
    return p;
  }
  BoxFace<D> rect_of(std::size_t k) const {
    const IVec<D> p = cell_of(k);
    return rect(axis[k], p, p);
  }

  auto dist2_from(const P<D>& q) const {
    return [this, &q](std::int32_t i) { return geom::point_boxface_dist2<D>(q, rect_of(static_cast<std::size_t>(i))); };
  }
  std::pair<double, std::int32_t> nearest(const P<D>& q, std::int32_t warm = -1) const {
    const auto d2 = dist2_from(q);
    return bvh.nearest(q, d2, warm >= 0 ? d2(warm) : std::numeric_limits<double>::infinity(), warm);
  }
  template <class Near>
  bool any_within(const P<D>& q, Near&& near, std::int32_t* found = nullptr) const {
    return bvh.any_within(q, dist2_from(q), near, found);
  }
  // A face's box is the face, and the box distance the BVH prunes with is
  // computed axis by axis as the face's: whenever one face passes a monotone
  // test, any_within finds one too. So testing a remembered face first
  // (certify_piece's hint) cannot change an answer.
  static constexpr bool kBoxIsTarget = true;

  template <std::size_t N>
  double upper(const std::array<P<D>, N>& corners, std::int32_t id) const {
    const BoxFace<D> r = rect_of(static_cast<std::size_t>(id));
    double ub = 0;
    for (const auto& c : corners) ub = std::max(ub, geom::point_boxface_dist2<D>(c, r));
    // A block of faces in the same plane spanning the piece's shadow, if the
    // material's boundary contains all of them: a bigger convex candidate.
    const int a = axis[static_cast<std::size_t>(id)];
    IVec<D> p0 = cell_of(static_cast<std::size_t>(id)), p1 = p0;
    std::int64_t cells = 1;
    for (int b = 0; b < D; ++b) {
      if (b == a) continue;
      double mn = corners[0][b], mx = corners[0][b];
      for (const auto& c : corners) mn = std::min(mn, c[b]), mx = std::max(mx, c[b]);
      p0[b] = static_cast<std::int64_t>(std::floor(mn / scale[b]));
      p1[b] = static_cast<std::int64_t>(std::ceil(mx / scale[b])) - 1;
      p1[b] = std::max(p1[b], p0[b]);
      p0[b] = std::max<std::int64_t>(p0[b], 0);
      p1[b] = std::min<std::int64_t>(p1[b], pdims[b] - 3);
      if (p1[b] < p0[b]) return std::sqrt(ub);
      cells *= p1[b] - p0[b] + 1;
    }
    if (cells <= 64) {
      bool all = true;
      IVec<D> p = p0;
      if constexpr (D == 3) {
        const int b = (a + 1) % 3, c = (a + 2) % 3;
        for (p[b] = p0[b]; p[b] <= p1[b] && all; ++p[b])
          for (p[c] = p0[c]; p[c] <= p1[c] && all; ++p[c]) all = member(a, p);
      } else {
        const int b = 1 - a;
        for (p[b] = p0[b]; p[b] <= p1[b] && all; ++p[b]) all = member(a, p);
      }
      if (all) {
        const auto block = rect(a, p0, p1);
        double ub2 = 0;
        for (const auto& c : corners) ub2 = std::max(ub2, geom::point_boxface_dist2<D>(c, block));
        ub = std::min(ub, ub2);
      }
    }
    return std::sqrt(ub);
  }
};

template <int D>
double facet_dist2(const P<D>& q, const std::array<P<D>, D>& t) {
  if constexpr (D == 3)
    return geom::point_triangle_dist2(q, t[0], t[1], t[2]);
  else
    return geom::point_segment_dist2<2>(q, t[0], t[1]);
}

// M_L: mesh facets of one material, as a target set.
template <int D>
struct FacetTargets {
  std::vector<std::array<P<D>, D>> tri;
  std::vector<std::array<std::int32_t, D>> partners;  // coplanar neighbours with a convex union, -1 none
  Bvh<D> bvh;

  double slack = 0;

  void build(const std::vector<MeshFacet<D>>& facets, const std::vector<std::int32_t>& ids,
             const std::vector<Vec<D>>& pts, const std::vector<std::array<std::int64_t, D>>& ipts, double pair_slack) {
    slack = pair_slack;
    tri.resize(ids.size());
    partners.assign(ids.size(), {});
    for (auto& p : partners) p.fill(-1);
    std::vector<P<D>> lo(ids.size()), hi(ids.size());
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const auto& f = facets[static_cast<std::size_t>(ids[k])];
      for (int j = 0; j < D; ++j) tri[k][j] = pts[static_cast<std::size_t>(f.v[j])];
      lo[k] = hi[k] = tri[k][0];
      for (const auto& v : tri[k])
        for (int a = 0; a < D; ++a) lo[k][a] = std::min(lo[k][a], v[a]), hi[k][a] = std::max(hi[k][a], v[a]);
    }
    bvh.build(lo, hi);
    find_partners(facets, ids, ipts);
  }

  // Facets sharing an edge (3D) or an endpoint (2D), coplanar, whose union is
  // convex: their union is a convex candidate. Exact on the lattice.
  void find_partners(const std::vector<MeshFacet<D>>& facets, const std::vector<std::int32_t>& ids,
                     const std::vector<std::array<std::int64_t, D>>& ipts) {
    auto ip = [&](std::int32_t v) { return ipts[static_cast<std::size_t>(v)]; };
    // (shared element key, facet, index of the opposite vertex / far endpoint)
    struct Inc {
      std::int64_t a, b;
      std::int32_t facet, other;
    };
    std::vector<Inc> inc(ids.size() * (D == 3 ? 3 : 2));
    auto incidences = [&](std::size_t k) {
      const auto& v = facets[static_cast<std::size_t>(ids[k])].v;
      if constexpr (D == 3) {
        for (int e = 0; e < 3; ++e) {
          const std::int32_t x = v[e], y = v[(e + 1) % 3];
          inc[3 * k + static_cast<std::size_t>(e)] = {std::min(x, y), std::max(x, y), static_cast<std::int32_t>(k), v[(e + 2) % 3]};
        }
      } else {
        inc[2 * k] = {v[0], -1, static_cast<std::int32_t>(k), v[1]};
        inc[2 * k + 1] = {v[1], -1, static_cast<std::int32_t>(k), v[0]};
      }
    };
    // (a, b, facet) is unique, so the sorted order does not depend on the sort.
    auto less = [](const Inc& x, const Inc& y) { return std::tie(x.a, x.b, x.facet) < std::tie(y.a, y.b, y.facet); };
    const bool parallel = ids.size() >= 4096;
    if (parallel) {
      tbb::parallel_for(std::size_t(0), ids.size(), incidences);
      tbb::parallel_sort(inc.begin(), inc.end(), less);
    } else {
      for (std::size_t k = 0; k < ids.size(); ++k) incidences(k);
      std::sort(inc.begin(), inc.end(), less);
    }
    // Groups of incidences on one element; per incidence, which others of its
    // group form a convex pair with it (bit j - group start), found in parallel.
    std::vector<std::size_t> starts;
    for (std::size_t b = 0; b < inc.size(); ++b)
      if (b == 0 || inc[b].a != inc[b - 1].a || inc[b].b != inc[b - 1].b) starts.push_back(b);
    starts.push_back(inc.size());
    auto convex = [&](std::size_t i, std::size_t j) {
      if constexpr (D == 3) {
        const auto A = ip(static_cast<std::int32_t>(inc[i].a)), B = ip(static_cast<std::int32_t>(inc[i].b));
        return convex_pair(A, B, ip(inc[i].other), ip(inc[j].other));
      } else {
        const auto S = ip(static_cast<std::int32_t>(inc[i].a)), A = ip(inc[i].other), B = ip(inc[j].other);
        // A-S-B collinear with S between A and B: the union is one segment.
        const geom::i128 cr = geom::i128(S[0] - A[0]) * (B[1] - A[1]) - geom::i128(S[1] - A[1]) * (B[0] - A[0]);
        const geom::i128 dt = geom::i128(S[0] - A[0]) * (B[0] - S[0]) + geom::i128(S[1] - A[1]) * (B[1] - S[1]);
        return cr == 0 && dt > 0;
      }
    };
    std::vector<std::uint64_t> pairs(inc.size(), 0);
    auto group = [&](std::size_t g) {
      const std::size_t b = starts[g], e = starts[g + 1];
      if (e - b > 64) return;  // paired below, one by one
      for (std::size_t i = b; i < e; ++i)
        for (std::size_t j = b; j < e; ++j)
          if (i != j && convex(i, j)) pairs[i] |= std::uint64_t(1) << (j - b);
    };
    const std::size_t groups = starts.size() - 1;
    if (parallel)
      tbb::parallel_for(std::size_t(0), groups, group);
    else
      for (std::size_t g = 0; g < groups; ++g) group(g);
    // Slots filled in element order, as found.
    auto add = [&](std::size_t i, std::size_t j) {
      for (auto& slot : partners[static_cast<std::size_t>(inc[i].facet)])
        if (slot < 0) {
          slot = inc[j].facet;
          break;
        }
    };
    for (std::size_t g = 0; g < groups; ++g) {
      const std::size_t b = starts[g], e = starts[g + 1];
      for (std::size_t i = b; i < e; ++i) {
        if (e - b > 64) {
          for (std::size_t j = b; j < e; ++j)
            if (i != j && convex(i, j)) add(i, j);
          continue;
        }
        for (std::uint64_t bits = pairs[i]; bits; bits &= bits - 1) add(i, b + static_cast<std::size_t>(std::countr_zero(bits)));
      }
    }
  }

  static bool convex_pair(const geom::I3& a, const geom::I3& b, const geom::I3& c, const geom::I3& d) {
    if (geom::orient3d(a, b, c, d) != 0) return false;
    // Project on the plane of the dominant normal component.
    const geom::i128 ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    const geom::i128 vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
    const geom::i128 nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    const geom::i128 ax = nx < 0 ? -nx : nx, ay = ny < 0 ? -ny : ny, az = nz < 0 ? -nz : nz;
    if (ax == 0 && ay == 0 && az == 0) return false;  // degenerate facet
    const int drop = (ax >= ay && ax >= az) ? 0 : (ay >= az ? 1 : 2);
    auto pr = [&](const geom::I3& p) {
      return geom::I2{p[(drop + 1) % 3], p[(drop + 2) % 3]};
    };
    const auto A = pr(a), B = pr(b), C = pr(c), Dd = pr(d);
    const int s1 = geom::orient2d(A, B, C), s2 = geom::orient2d(A, B, Dd);
    if (s1 * s2 >= 0) return false;  // same side: overlapping, not a quad
    const int s3 = geom::orient2d(C, Dd, A), s4 = geom::orient2d(C, Dd, B);
    return s3 * s4 <= 0;
  }

  std::size_t size() const { return tri.size(); }
  auto dist2_from(const P<D>& q) const {
    return [this, &q](std::int32_t i) { return facet_dist2<D>(q, tri[static_cast<std::size_t>(i)]); };
  }
  std::pair<double, std::int32_t> nearest(const P<D>& q, std::int32_t warm = -1) const {
    const auto d2 = dist2_from(q);
    return bvh.nearest(q, d2, warm >= 0 ? d2(warm) : std::numeric_limits<double>::infinity(), warm);
  }
  template <class Near>
  bool any_within(const P<D>& q, Near&& near, std::int32_t* found = nullptr) const {
    return bvh.any_within(q, dist2_from(q), near, found);
  }
  // A triangle's distance and its box's are computed differently: a
  // remembered triangle could pass a test at the rounding edge where the
  // search would not find it, so certify_piece takes no hint here.
  static constexpr bool kBoxIsTarget = false;

  template <std::size_t N>
  double upper(const std::array<P<D>, N>& corners, std::int32_t id) const {
    const auto& t = tri[static_cast<std::size_t>(id)];
    double ub = 0;
    for (const auto& c : corners) ub = std::max(ub, facet_dist2<D>(c, t));
    for (std::int32_t j : partners[static_cast<std::size_t>(id)]) {
      if (j < 0) break;
      const auto& u = tri[static_cast<std::size_t>(j)];
      double ub2 = 0;
      for (const auto& c : corners) ub2 = std::max(ub2, std::min(facet_dist2<D>(c, t), facet_dist2<D>(c, u)));
      // The pair is convex after rounding to the predicate lattice; the true
      // facets are within `slack`/2 of the rounded ones.
      const double s2 = std::sqrt(ub2) + slack;
      ub = std::min(ub, s2 * s2);
    }
    return std::sqrt(ub);
  }
};

// ---------------------------------------------------------------- pieces

// A simplex piece (triangle in 3D, segment in 2D) of a mesh facet.
template <int D>
struct SimplexPiece {
  static constexpr std::size_t N = D;
  std::array<P<D>, D> c;
  P<D> centre() const {
    P<D> m{};
    for (const auto& v : c)
      for (int a = 0; a < D; ++a) m[a] += v[a] / D;
    return m;
  }
  // The largest distance from a point of the piece to its nearest corner:
  // for a triangle the circumradius, or half the longest side when an angle
  // is obtuse (the circumcentre is then outside); for a segment half its
  // length.
  double covering_radius() const {
    if constexpr (D == 3) {
      const double a2 = geom::dist2<D>(c[1], c[2]), b2 = geom::dist2<D>(c[2], c[0]), e2 = geom::dist2<D>(c[0], c[1]);
      const double m2 = std::max({a2, b2, e2});
      if (2 * m2 >= a2 + b2 + e2) return 0.5 * std::sqrt(m2);  // right or obtuse: m2 >= the other two
      P<D> u{}, v{};
      for (int k = 0; k < D; ++k) u[k] = c[1][k] - c[0][k], v[k] = c[2][k] - c[0][k];
      const double cx = u[1] * v[2] - u[2] * v[1], cy = u[2] * v[0] - u[0] * v[2], cz = u[0] * v[1] - u[1] * v[0];
      const double area2 = cx * cx + cy * cy + cz * cz;  // (2 · area)^2
      return 0.5 * std::sqrt(a2 * b2 * e2 / area2);  // R = abc / (4 · area)
    } else {
      return 0.5 * std::sqrt(geom::dist2<D>(c[0], c[1]));
    }
  }
  template <class F>
  void split(F&& push) const {
    auto mid = [](const P<D>& x, const P<D>& y) {
      P<D> m{};
      for (int a = 0; a < D; ++a) m[a] = 0.5 * (x[a] + y[a]);
      return m;
    };
    if constexpr (D == 3) {
      const auto ab = mid(c[0], c[1]), bc = mid(c[1], c[2]), ca = mid(c[2], c[0]);
      push(SimplexPiece{{c[0], ab, ca}});
      push(SimplexPiece{{ab, c[1], bc}});
      push(SimplexPiece{{ca, bc, c[2]}});
      push(SimplexPiece{{ab, bc, ca}});
    } else {
      const auto m = mid(c[0], c[1]);
      push(SimplexPiece{{c[0], m}});
      push(SimplexPiece{{m, c[1]}});
    }
  }
};

// A box-face piece (rectangle in 3D, segment in 2D) of a voxel face.
template <int D>
struct BoxPiece {
  static constexpr std::size_t N = std::size_t(1) << (D - 1);
  std::array<P<D>, N> c;  // corners; c[0] = lo, c[N-1] = hi
  int axis;
  static BoxPiece from(const BoxFace<D>& f) {
    BoxPiece p;
    p.axis = f.axis;
    for (std::size_t k = 0; k < N; ++k) {
      int bit = 0;
      for (int a = 0; a < D; ++a) {
        if (a == f.axis) {
          p.c[k][a] = f.c;
        } else {
          p.c[k][a] = ((k >> bit) & 1) ? f.hi[a] : f.lo[a];
          ++bit;
        }
      }
    }
    return p;
  }
  P<D> centre() const {
    P<D> m{};
    for (int a = 0; a < D; ++a) m[a] = 0.5 * (c[0][a] + c[N - 1][a]);
    return m;
  }
  // The largest distance from a point of the box to its nearest corner: half
  // the diagonal (at the centre).
  double covering_radius() const { return 0.5 * std::sqrt(geom::dist2<D>(c[0], c[N - 1])); }
  template <class F>
  void split(F&& push) const {
    const P<D> m = centre();
    for (std::size_t k = 0; k < N; ++k) {
      BoxFace<D> f;
      f.axis = axis;
      f.c = c[0][axis];
      int bit = 0;
      for (int a = 0; a < D; ++a) {
        if (a == axis) {
          f.lo[a] = f.hi[a] = f.c;
          continue;
        }
        const bool upper = (k >> bit++) & 1;
        f.lo[a] = upper ? m[a] : c[0][a];
        f.hi[a] = upper ? c[N - 1][a] : m[a];
      }
      push(from(f));
    }
  }
};

template <int D, std::size_t N>
double radius(const std::array<P<D>, N>& c, const P<D>& m) {
  double r = 0;
  for (const auto& v : c) r = std::max(r, geom::dist2<D>(v, m));
  return std::sqrt(r);
}

// targets.nearest(q), remembered for the last points asked: a split's
// children share their corners with it and with each other (and a box's
// centre is a corner of its four children), so in a branch and bound most
// corners were probed already. nearest() is a function of the point, so the
// answers are the same as asking again.
template <int D>
struct RecentNearest {
  static constexpr int kSize = 32;
  std::array<P<D>, kSize> at;
  std::array<std::pair<double, std::int32_t>, kSize> found;
  int filled = 0, next = 0;
  template <class Targets>
  std::pair<double, std::int32_t> operator()(const Targets& targets, const P<D>& q) {
    for (int k = 0; k < filled; ++k)
      if (at[static_cast<std::size_t>(k)] == q) return found[static_cast<std::size_t>(k)];
    const auto r = targets.nearest(q);
    at[static_cast<std::size_t>(next)] = q, found[static_cast<std::size_t>(next)] = r;
    next = (next + 1) % kSize, filled = std::min(filled + 1, kSize);
    return r;
  }
};

// h(sources, targets) with a certified bracket.
template <int D, class Piece, class Targets>
DirectedDistance directed(const std::vector<Piece>& sources, const Targets& targets, double tol) {
  DirectedDistance out;
  if (sources.empty()) {
    out.defined = false;
    return out;
  }
  if (targets.bvh.nodes.empty()) {
    out.infinite = true;
    out.lo = out.hi = std::numeric_limits<double>::infinity();
    return out;
  }
  const std::size_t n = sources.size();
  // Deterministic for any thread count: each phase prunes against the lower
  // bound the previous phases reached (fixed while it runs), and the branch
  // and bound of one piece also against what that piece found itself.
  tbb::combinable<Best<D>> best;
  std::vector<double> ub(n);
  auto lower_of = [&] {
    double lo = 0;
    best.combine_each([&](const Best<D>& b) { lo = std::max(lo, b.d); });
    return lo;
  };

  // Phase 1: centre of every primitive. Sources in order are mostly
  // neighbours: each search starts from the last one's answer, within chunks
  // that do not depend on the scheduling (simple_partitioner), since the
  // answer's id among equally near targets may depend on the start.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 512), [&](const auto& r) {
    auto& b = best.local();
    std::int32_t warm = -1;
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const auto& s = sources[i];
      const P<D> m = s.centre();
      const auto [d2, id] = targets.nearest(m, warm);
      warm = id;
      const double d = std::sqrt(d2);
      b.offer(d, m);
      ub[i] = std::min(targets.upper(s.c, id), d + radius<D>(s.c, m));
    }
  }, tbb::simple_partitioner());
  // Phase 2: corners of the unresolved ones, raising the lower bound before refining.
  const double lower1 = lower_of();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& r) {
    auto& b = best.local();
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      if (ub[i] <= lower1 + tol) continue;
      for (const auto& c : sources[i].c) {
        const auto [d2, id] = targets.nearest(c);
        b.offer(std::sqrt(d2), c);
        ub[i] = std::min(ub[i], targets.upper(sources[i].c, id));
      }
    }
  });
  // Phase 3: branch and bound on what is left, the pieces with the largest
  // upper bounds first, in batches: each batch prunes against the lower bound
  // reached before it (fixed while it runs) and each piece also against its
  // own finds, so the result does not depend on the scheduling.
  double lower = lower_of();
  double h_all = 0;
  std::vector<std::uint32_t> open;
  for (std::size_t i = 0; i < n; ++i) {
    if (ub[i] <= lower + tol)
      h_all = std::max(h_all, ub[i]);
    else
      open.push_back(static_cast<std::uint32_t>(i));
  }
  std::sort(open.begin(), open.end(), [&](std::uint32_t x, std::uint32_t y) { return ub[x] > ub[y] || (ub[x] == ub[y] && x < y); });
  tbb::combinable<double> high([] { return 0.0; });
  for (std::size_t b = 0, size = 64; b < open.size(); b += size, size = std::min<std::size_t>(size * 2, 4096)) {
    const std::size_t e = std::min(open.size(), b + size);
    const double frozen = lower;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(b, e, 8), [&](const auto& r) {
      auto& best_here = best.local();
      auto& h = high.local();
      std::vector<std::pair<Piece, int>> stack;
      for (std::size_t k = r.begin(); k != r.end(); ++k) {
        const std::size_t i = open[k];
        if (ub[i] <= frozen + tol) {
          h = std::max(h, ub[i]);
          continue;
        }
        double low = frozen;  // this piece's own lower bound from here on
        auto see = [&](double d, const P<D>& q) {
          low = std::max(low, d);
          best_here.offer(d, q);
        };
        RecentNearest<D> recent;
        stack.clear();
        sources[i].split([&](const Piece& p) { stack.emplace_back(p, 1); });
        while (!stack.empty()) {
          auto [p, depth] = stack.back();
          stack.pop_back();
          const P<D> m = p.centre();
          const double rad = radius<D>(p.c, m);
          const auto [d2, id] = recent(targets, m);
          const double d = std::sqrt(d2);
          see(d, m);
          double u = std::min(targets.upper(p.c, id), d + rad);
          if (u > low + tol) {
            for (const auto& c : p.c) {
              const auto [cd2, cid] = recent(targets, c);
              see(std::sqrt(cd2), c);
              u = std::min(u, targets.upper(p.c, cid));
            }
          }
          if (u <= low + tol || rad <= 0.5 * tol || depth >= kMaxDepth) {
            h = std::max(h, u);
            continue;
          }
          p.split([&, next = depth + 1](const Piece& q) { stack.emplace_back(q, next); });
        }
      }
    });
    lower = lower_of();
  }
  Best<D> all;
  best.combine_each([&](const Best<D>& b) {
    if (b.d > all.d || (b.d == all.d && b.where < all.where)) all = b;
  });
  out.lo = std::max(0.0, all.d);
  out.hi = std::max({out.lo, h_all, high.combine([](double x, double y) { return std::max(x, y); })});
  for (int a = 0; a < D; ++a) out.where[static_cast<std::size_t>(a)] = all.where[a];
  return out;
}


// Is max over the piece of the distance to the targets certainly <= bound?
// Refines the piece down to radius tol/2; a piece that cannot be certified by
// then counts as violating.
//
// `hint` (optional, FaceTargets only): a target that certified a piece
// before, tested first at every piece, and set to each target the search
// finds. Neighbouring pieces are mostly certified by the same face, found
// then without a search; the answer is the same (kBoxIsTarget).
template <int D, class Piece, class Targets>
bool certify_piece(const Piece& piece, const Targets& targets, double bound, double tol,
                   std::vector<std::pair<Piece, int>>& stack, std::int32_t* hint = nullptr) {
  if (targets.bvh.nodes.empty()) return false;
  if constexpr (!Targets::kBoxIsTarget) hint = nullptr;
  if (hint && (*hint < 0 || static_cast<std::size_t>(*hint) >= targets.size())) *hint = -1;
  RecentNearest<D> recent;
  auto nearest = [&](const P<D>& q) { return recent(targets, q); };
  stack.clear();
  stack.emplace_back(piece, 0);
  while (!stack.empty()) {
    auto [p, depth] = stack.back();
    stack.pop_back();
    const P<D> m = p.centre();
    const double rad = radius<D>(p.c, m);
    // Certified by the centre's distance if any target is near enough: found
    // without searching for the nearest (which would certify too, by the
    // same test, since sqrt and + are monotone).
    auto near = [&](double x2) { return std::sqrt(x2) + rad <= bound; };
    if (hint && *hint >= 0 && near(targets.dist2_from(m)(*hint))) continue;
    if (targets.any_within(m, near, hint)) continue;
    const auto [d2, id] = nearest(m);
    const double d = std::sqrt(d2);
    if (d > bound) return false;  // a point of the piece is certainly too far
    double u = std::min(targets.upper(p.c, id), d + rad);
    if (u > bound) {
      // The distance is 1-Lipschitz: every point is within the farthest
      // corner's distance plus the covering radius (nearest corner).
      double far = 0;
      for (const auto& c : p.c) {
        const auto [cd2, cid] = nearest(c);
        const double cd = std::sqrt(cd2);
        if (cd > bound) return false;
        far = std::max(far, cd);
        u = std::min(u, targets.upper(p.c, cid));
      }
      u = std::min(u, far + p.covering_radius());
    }
    if (u <= bound) continue;
    if (rad <= 0.5 * tol || depth >= kMaxDepth) return false;
    p.split([&, next = depth + 1](const Piece& q) { stack.emplace_back(q, next); });
  }
  return true;
}

// Is every point of reference face r certainly within `bound` of the
// targets? Certified piece by piece along the lattice (for_each_lattice_piece).
template <int D, class Targets>
bool certify_face(const geom::BoxFace<D>& r, const Targets& targets, double bound, double tol,
                  std::vector<std::pair<BoxPiece<D>, int>>& stack) {
  bool ok = true;
  for_each_lattice_piece<D>(r, [&](const geom::BoxFace<D>& q) {
    if (ok) ok = certify_piece<D>(BoxPiece<D>::from(q), targets, bound, tol, stack);
  });
  return ok;
}

// Decides for every source piece whether max over it of the distance to the
// targets is certainly <= bound (see certify_piece). Returns one flag per
// source: 1 = violates (or cannot be certified).
// With `subset`, only the sources it lists, one flag per entry of it (no
// copy of the sources).
template <int D, class Piece, class Targets>
std::vector<char> violations(const std::vector<Piece>& sources, const Targets& targets, double bound, double tol,
                             const std::vector<std::uint32_t>* subset = nullptr) {
  const std::size_t n = subset ? subset->size() : sources.size();
  std::vector<char> bad(n, 0);
  if (n == 0) return bad;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 64), [&](const auto& r) {
    std::vector<std::pair<Piece, int>> stack;
    std::int32_t hint = -1;  // sources in order are mostly neighbours
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      bad[i] = !certify_piece<D>(sources[subset ? (*subset)[i] : i], targets, bound, tol, stack, &hint);
  });
  return bad;
}

}  // namespace hord::detail::engine
