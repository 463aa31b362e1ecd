// Unit tests of the decimation's acceptance rules (src/decimate/), one group
// per rule: quality_rule, strata, link_conditions, embedding,
// fidelity_witnesses, single_manifold. Each test builds a small configuration
// whose right answer is known by construction (hand-built tetrahedra, a
// Freudenthal grid with labels by cube, or a tiny image filled by the real
// pipeline) and checks the rule's documented contract on it. Where a
// precondition of the argument is not obvious by construction (a distance, a
// stratum), the test computes it independently and asserts it first.
#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <numeric>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "decimate/decimate.hpp"
#include "hord/phantom.hpp"
#include "decimate/embedding.hpp"
#include "decimate/fidelity_witnesses.hpp"
#include "decimate/link_conditions.hpp"
#include "decimate/mesh_state.hpp"
#include "decimate/quiet_blocks.hpp"
#include "decimate/quality_rule.hpp"
#include "decimate/single_manifold.hpp"
#include "decimate/strata.hpp"
#include "fill/fill.hpp"
#include "hord/error.hpp"
#include "hord/iso_grid.hpp"
#include "octree/linear_tree.hpp"
#include "surface/disk_test.hpp"
#include "surface/refine.hpp"

using namespace hord;
using namespace hord::decimate;

namespace {

using Tet = std::array<L3, 4>;
using Cell = std::array<std::int32_t, 4>;

// ---------------------------------------------------------------------------
// Independent geometry (the test's own, not the rules' code).

std::int64_t det3(const L3& p0, const L3& p1, const L3& p2, const L3& p3) {
  std::int64_t m[3][3];
  const L3* q[3] = {&p1, &p2, &p3};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m[r][c] = std::int64_t((*q[r])[c]) - p0[c];
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

// The 4x4 determinant |p_i 1| by cofactor expansion (a different formula from
// orient64's); equals -orient for the convention orient = det[p1-p0, p2-p0, p3-p0].
std::int64_t det4_homogeneous(const Tet& t) {
  std::int64_t m[4][4];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 3; ++c) m[r][c] = t[static_cast<std::size_t>(r)][c];
    m[r][3] = 1;
  }
  auto minor3 = [&](int skip_row, int skip_col) {
    std::int64_t a[3][3];
    int rr = 0;
    for (int r = 0; r < 4; ++r) {
      if (r == skip_row) continue;
      int cc = 0;
      for (int c = 0; c < 4; ++c) {
        if (c == skip_col) continue;
        a[rr][cc++] = m[r][c];
      }
      ++rr;
    }
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  };
  std::int64_t d = 0;
  for (int c = 0; c < 4; ++c) d += ((c % 2) ? -1 : 1) * m[0][c] * minor3(0, c);
  return d;
}

// The smallest dihedral angle in degrees, measured in the plane perpendicular
// to each edge (not from face normals, as dihedral_ok does).
double min_dihedral_deg(const Tet& t) {
  double best = 180;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      int o[2], k = 0;
      for (int x = 0; x < 4; ++x)
        if (x != i && x != j) o[k++] = x;
      double e[3], w[2][3];
      for (int c = 0; c < 3; ++c) e[c] = t[static_cast<std::size_t>(j)][c] - t[static_cast<std::size_t>(i)][c];
      const double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
      for (int m = 0; m < 2; ++m) {
        double v[3], ve = 0;
        for (int c = 0; c < 3; ++c) v[c] = t[static_cast<std::size_t>(o[m])][c] - t[static_cast<std::size_t>(i)][c], ve += v[c] * e[c];
        for (int c = 0; c < 3; ++c) w[m][c] = v[c] - ve / ee * e[c];
      }
      const double d = w[0][0] * w[1][0] + w[0][1] * w[1][1] + w[0][2] * w[1][2];
      const double n0 = std::sqrt(w[0][0] * w[0][0] + w[0][1] * w[0][1] + w[0][2] * w[0][2]);
      const double n1 = std::sqrt(w[1][0] * w[1][0] + w[1][1] * w[1][1] + w[1][2] * w[1][2]);
      best = std::min(best, std::acos(std::clamp(d / (n0 * n1), -1.0, 1.0)) * 180 / std::numbers::pi);
    }
  return best;
}

Tet positive(Tet t) {
  if (det3(t[0], t[1], t[2], t[3]) < 0) std::swap(t[2], t[3]);
  return t;
}

using P3 = std::array<double, 3>;
double dot(const P3& a, const P3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
P3 sub(const P3& a, const P3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dist_point_segment(const P3& p, const P3& a, const P3& b) {
  const P3 ab = sub(b, a), ap = sub(p, a);
  const double t = std::clamp(dot(ap, ab) / dot(ab, ab), 0.0, 1.0);
  const P3 q{a[0] + t * ab[0] - p[0], a[1] + t * ab[1] - p[1], a[2] + t * ab[2] - p[2]};
  return std::sqrt(dot(q, q));
}
// Point-triangle distance: the plane's foot when it lies inside, else the nearest edge.
double dist_point_triangle(const P3& p, const P3& a, const P3& b, const P3& c) {
  const P3 ab = sub(b, a), ac = sub(c, a);
  const P3 n{ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2], ab[0] * ac[1] - ab[1] * ac[0]};
  const double nn = dot(n, n);
  if (nn > 0) {
    const double h = dot(sub(p, a), n) / nn;
    const P3 f{p[0] - h * n[0], p[1] - h * n[1], p[2] - h * n[2]};
    auto side = [&](const P3& u, const P3& v) {
      const P3 uv = sub(v, u), uf = sub(f, u);
      const P3 x{uv[1] * uf[2] - uv[2] * uf[1], uv[2] * uf[0] - uv[0] * uf[2], uv[0] * uf[1] - uv[1] * uf[0]};
      return dot(x, n) >= 0;
    };
    if (side(a, b) && side(b, c) && side(c, a)) return std::abs(h) * std::sqrt(nn);
  }
  return std::min({dist_point_segment(p, a, b), dist_point_segment(p, b, c), dist_point_segment(p, c, a)});
}

// ---------------------------------------------------------------------------
// Hand-built states (State holds a VertexLists, which does not move: heap).

std::unique_ptr<State> make_state(const std::vector<L3>& pts, const std::vector<Cell>& tets, const std::vector<std::int32_t>& labels) {
  auto s = std::make_unique<State>();
  s->pts = pts;
  // u0 = 0: RootedGrid::to_u with origin 0.
  s->tets = tets;
  s->lab = labels;
  s->alive.assign(tets.size(), 1);
  s->inc.init(pts.size());
  for (std::size_t t = 0; t < tets.size(); ++t)
    for (auto v : tets[t]) s->inc.add(static_cast<std::size_t>(v), static_cast<std::int32_t>(t));
  return s;
}

// Orders c so that its tetrahedron is positively oriented.
Cell orient_cell(const std::vector<L3>& pts, Cell c) {
  auto P = [&](int k) { return pts[static_cast<std::size_t>(c[static_cast<std::size_t>(k)])]; };
  const std::int64_t d = det3(P(0), P(1), P(2), P(3));
  EXPECT_NE(d, 0) << "degenerate tetrahedron in a hand-built configuration";
  if (d < 0) std::swap(c[2], c[3]);
  return c;
}

std::int32_t vid(const State& s, const L3& p) {
  for (std::size_t i = 0; i < s.pts.size(); ++i)
    if (s.pts[i] == p) return static_cast<std::int32_t>(i);
  ADD_FAILURE() << "no vertex at " << p[0] << "," << p[1] << "," << p[2];
  return -1;
}

std::int32_t tet_id(const State& s, std::array<std::int32_t, 4> c) {
  std::sort(c.begin(), c.end());
  for (std::size_t t = 0; t < s.tets.size(); ++t) {
    auto d = s.tets[t];
    std::sort(d.begin(), d.end());
    if (d == c) return static_cast<std::int32_t>(t);
  }
  ADD_FAILURE() << "no such tetrahedron";
  return -1;
}

Star star_of(const State& s, std::int32_t v) {
  FaceScratch fs;
  Star st;
  st.build(s, v, fs);
  return st;
}

// The cube [0,4]^3 around its diagonal b0 = (0,0,0) .. c = (4,4,4) and the
// skew hexagon r0..r5 of the other corners (consecutive ones differ along one
// axis). Vertex ids: b0 0, c 1, a 2 (the cube centre (2,2,2)), r_k 3 + k.
const L3 kB0{0, 0, 0}, kC{4, 4, 4}, kCentre{2, 2, 2};
const std::array<L3, 6> kRing{{{4, 0, 0}, {4, 4, 0}, {0, 4, 0}, {0, 4, 4}, {0, 0, 4}, {4, 0, 4}}};
constexpr std::int32_t kIdB0 = 0, kIdC = 1, kIdA = 2;
constexpr std::int32_t ring_id(int k) { return 3 + ((k % 6) + 6) % 6; }

std::vector<L3> cube_points() {
  std::vector<L3> p{kB0, kC, kCentre};
  p.insert(p.end(), kRing.begin(), kRing.end());
  return p;
}

// The six Kuhn tetrahedra (b0, c, r_k, r_k+1) of the cube (all of label 1):
// min dihedral angle exactly 45°.
std::unique_ptr<State> kuhn_cube(std::vector<L3> extra_pts = {}, std::vector<Cell> extra_tets = {}) {
  auto pts = cube_points();
  pts.insert(pts.end(), extra_pts.begin(), extra_pts.end());
  std::vector<Cell> tets;
  for (int k = 0; k < 6; ++k) tets.push_back(orient_cell(pts, {kIdB0, kIdC, ring_id(k), ring_id(k + 1)}));
  for (auto c : extra_tets) tets.push_back(c);
  std::vector<std::int32_t> labels(tets.size(), 1);
  return make_state(pts, tets, labels);
}

// The Kuhn cube with its diagonal split at the centre a: lower tetrahedra
// L_k = (b0, a, r_k, r_k+1) and upper U_k = (a, c, r_k, r_k+1) with the given
// labels (-1: left out). Collapsing a -> b0 gives back the Kuhn tetrahedra.
std::unique_ptr<State> split_cube(const std::array<int, 6>& lower, const std::array<int, 6>& upper,
                                  std::vector<L3> extra_pts = {}) {
  auto pts = cube_points();
  pts.insert(pts.end(), extra_pts.begin(), extra_pts.end());
  std::vector<Cell> tets;
  std::vector<std::int32_t> labels;
  for (int k = 0; k < 6; ++k)
    if (lower[static_cast<std::size_t>(k)] >= 0)
      tets.push_back(orient_cell(pts, {kIdB0, kIdA, ring_id(k), ring_id(k + 1)})), labels.push_back(lower[static_cast<std::size_t>(k)]);
  for (int k = 0; k < 6; ++k)
    if (upper[static_cast<std::size_t>(k)] >= 0)
      tets.push_back(orient_cell(pts, {kIdA, kIdC, ring_id(k), ring_id(k + 1)})), labels.push_back(upper[static_cast<std::size_t>(k)]);
  return make_state(pts, tets, labels);
}

// A Freudenthal (Kuhn) triangulation of n^3 cubes of side 2 (lattice
// coordinates 0..2n): each cube split into the six tetrahedra along its
// (1,1,1) diagonal. label(i, j, k, perm) gives each tetrahedron's label (-1:
// left out); perm indexes kPerms.
const int kPerms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
std::unique_ptr<State> freudenthal(int n, const std::function<int(int, int, int, int)>& label) {
  std::vector<L3> pts;
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) pts.push_back({2 * i, 2 * j, 2 * k});
  auto id = [&](int i, int j, int k) { return static_cast<std::int32_t>(i + (n + 1) * (j + (n + 1) * k)); };
  std::vector<Cell> tets;
  std::vector<std::int32_t> labels;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int p = 0; p < 6; ++p) {
          const int l = label(i, j, k, p);
          if (l < 0) continue;
          int q[3] = {i, j, k};
          Cell c{};
          c[0] = id(q[0], q[1], q[2]);
          for (int step = 0; step < 3; ++step) {
            ++q[kPerms[p][step]];
            c[static_cast<std::size_t>(step + 1)] = id(q[0], q[1], q[2]);
          }
          tets.push_back(orient_cell(pts, c));
          labels.push_back(l);
        }
  return make_state(pts, tets, labels);
}

// ---------------------------------------------------------------------------
// A tiny image through the real pipeline (refine, fill), set up as
// decimate.cpp does. Heap-allocated: the pieces point at each other.

struct Filled {
  Image3 image;
  IsoGrid<3> iso;
  surface::Refined rf;
  std::unique_ptr<State> s;
};

// With `decimated`, the mesh is the one decimate() returns (a mesh where
// most remaining edges are ones some rule refused to collapse).
std::unique_ptr<Filled> fill_image(Image3 image, double h, bool decimated = false) {
  auto f = std::make_unique<Filled>();
  f->image = std::move(image);
  f->iso = make_iso_grid(f->image);
  surface::RefineOptions ro;
  ro.h_im = ro.h_mi = h;
  ro.background = 0;
  f->rf = surface::refine(f->iso, ro);
  fill::LatticeTets lt = fill::fill_octree(f->rf.tree, f->rf.analysis, 0, false);
  if (decimated) {
    decimate::Options o;
    o.h_im = o.h_mi = h;
    (void)decimate::decimate(lt, {&f->iso, &f->rf.rooted, &f->rf.tree, &f->rf.reference}, o);
  }
  std::vector<std::int32_t> labels(lt.labels.begin(), lt.labels.end());
  f->s = make_state(lt.points, lt.tets, labels);
  for (int a = 0; a < 3; ++a) f->s->u0[static_cast<std::size_t>(a)] = static_cast<double>(f->rf.rooted.origin[a]);
  return f;
}

Image3 image_of(int n, const std::function<Label(int, int, int)>& label) {
  Image3 im;
  im.dims = {n, n, n};
  im.labels.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) im.labels[static_cast<std::size_t>(x + n * (y + n * z))] = label(x, y, z);
  return im;
}

// Material 1 in the voxels [lo, hi)^3 of an n^3 image, background 0 elsewhere.
Image3 box_image(int n, int lo, int hi) {
  return image_of(n, [&](int x, int y, int z) {
    return static_cast<Label>(x >= lo && x < hi && y >= lo && y < hi && z >= lo && z < hi ? 1 : 0);
  });
}

}  // namespace

// ===========================================================================
// quality_rule: QualityRule::dihedral_ok, orient64, QualityRule::small, moved_tets_ok

namespace {
const double kRegularDihedral = std::acos(1.0 / 3.0) * 180 / std::numbers::pi;  // 70.528779...°
// A regular tetrahedron on the lattice (alternate corners of a cube).
const Tet kRegular = positive({L3{0, 0, 0}, L3{2, 2, 0}, L3{2, 0, 2}, L3{0, 2, 2}});
// The path tetrahedron 0, e1, e1+e2, e1+e2+e3 of a cube: dihedral angles 45°
// (twice), 60° (once) and 90° (three times); min exactly 45°.
const Tet kKuhn = positive({L3{0, 0, 0}, L3{1, 0, 0}, L3{1, 1, 0}, L3{1, 1, 1}});
}  // namespace

// ===========================================================================
// VertexLists (the per-vertex lists every rule reads)

TEST(VertexLists, ExactSizesHoldTheirEntriesAndGrowWhenFull) {
  VertexLists L;
  L.init(std::vector<std::int32_t>{3, 0, 2});
  ASSERT_EQ(L.keys(), 3u);
  const std::size_t before = L.bytes();
  for (std::int32_t x : {7, 8, 9}) L.add(0, x);
  L.add(2, 5), L.add(2, 6);
  EXPECT_EQ(L.bytes(), before);  // sized exactly: no new storage while within the sizes
  // Beyond its size a list moves (contents and order kept); its neighbours are untouched.
  L.add(0, 10);
  L.add(1, 4);
  EXPECT_GT(L.bytes(), before);
  EXPECT_EQ(std::vector<std::int32_t>(L.begin(0), L.end(0)), (std::vector<std::int32_t>{7, 8, 9, 10}));
  EXPECT_EQ(std::vector<std::int32_t>(L.begin(1), L.end(1)), (std::vector<std::int32_t>{4}));
  EXPECT_EQ(std::vector<std::int32_t>(L.begin(2), L.end(2)), (std::vector<std::int32_t>{5, 6}));
  L.remove(0, 8);
  EXPECT_EQ(std::vector<std::int32_t>(L.begin(0), L.end(0)), (std::vector<std::int32_t>{7, 10, 9}));
  // Re-initialised with plain n, every list starts empty.
  L.init(2);
  EXPECT_EQ(L.size(0), 0u);
  EXPECT_EQ(L.size(1), 0u);
}

TEST(VertexLists, GivenUpSlotsServeOtherListsAndContentsStayThoseOfPlainVectors) {
  // Random edits of many lists from two threads, each on its own keys (the
  // parallel decimation edits only its region's), in rounds where a list
  // grows, is cleared, and another grows (as a collapse clears a and grows
  // b): every list must hold what a plain vector holds under the same edits,
  // and the slots given up by cleared and grown lists must be handed out
  // again, so the pool stays near what the lists hold.
  constexpr std::size_t n = 4000;
  std::vector<std::int32_t> sizes(n);
  for (std::size_t v = 0; v < n; ++v) sizes[v] = static_cast<std::int32_t>(v % 7);
  VertexLists L;
  L.init(sizes);
  std::vector<std::vector<std::int32_t>> want(n);
  const std::size_t start = L.bytes();
  tbb::parallel_for(0, 2, [&](int half) {
    std::mt19937 rng(static_cast<unsigned>(half) + 1);
    std::uniform_int_distribution<std::size_t> key(0, n / 2 - 1);
    for (int step = 0; step < 1000000; ++step) {
      const std::size_t v = 2 * key(rng) + static_cast<std::size_t>(half);
      auto& w = want[v];
      const auto o = rng() % 40;
      if (o < 36 || w.empty()) {
        const auto x = static_cast<std::int32_t>(rng() % 1000);
        L.add(v, x);
        w.push_back(x);
      } else if (o < 39) {
        // remove: the last entry takes the removed one's place
        const std::int32_t x = w[static_cast<std::size_t>(rng() % w.size())];
        L.remove(v, x);
        const auto it = std::find(w.begin(), w.end(), x);
        *it = w.back();
        w.pop_back();
      } else {
        L.clear(v);
        w.clear();
      }
    }
  });
  std::size_t largest = 0;
  for (std::size_t v = 0; v < n; ++v) {
    ASSERT_EQ(std::vector<std::int32_t>(L.begin(v), L.end(v)), want[v]) << v;
    largest = std::max(largest, want[v].size());
  }
  EXPECT_GT(largest, 16u);  // lists grew through several slot sizes
  // Measured: 8 MB with reuse (one 4 MB chunk per thread), 24 MB without.
  EXPECT_LT(L.bytes() - start, std::size_t(16) << 20);
}

TEST(QualityRule, RegularTetrahedronPassesBelowItsAngleAndFailsAbove) {
  ASSERT_NEAR(min_dihedral_deg(kRegular), kRegularDihedral, 1e-9);
  EXPECT_TRUE(QualityRule(15).dihedral_ok(kRegular));
  EXPECT_TRUE(QualityRule(19.47).dihedral_ok(kRegular));
  EXPECT_TRUE(QualityRule(70.5).dihedral_ok(kRegular));
  EXPECT_FALSE(QualityRule(70.6).dihedral_ok(kRegular));
  EXPECT_FALSE(QualityRule(89).dihedral_ok(kRegular));
}

TEST(QualityRule, ThresholdIsAHairAboveTheBound) {
  // Header: the threshold is the bound + 1e-6°, so an angle exactly at the
  // bound (or within the hair above it) is refused, and one 1e-6° above the
  // threshold passes.
  ASSERT_NEAR(min_dihedral_deg(kKuhn), 45.0, 1e-9);
  EXPECT_FALSE(QualityRule(45.0).dihedral_ok(kKuhn));
  EXPECT_FALSE(QualityRule(45.0 - 0.5e-6).dihedral_ok(kKuhn));
  EXPECT_TRUE(QualityRule(45.0 - 2e-6).dihedral_ok(kKuhn));
  EXPECT_TRUE(QualityRule(44.9).dihedral_ok(kKuhn));
  EXPECT_FALSE(QualityRule(50).dihedral_ok(kKuhn));  // its 45° angles fail although one is 60°

  EXPECT_FALSE(QualityRule(kRegularDihedral).dihedral_ok(kRegular));
  EXPECT_FALSE(QualityRule(kRegularDihedral - 0.5e-6).dihedral_ok(kRegular));
  EXPECT_TRUE(QualityRule(kRegularDihedral - 2e-6).dihedral_ok(kRegular));
}

TEST(QualityRule, SliverFails) {
  // Four points near a square: the two diagonals 1 apart in height.
  const Tet sliver = positive({L3{0, 0, 0}, L3{8, 8, 0}, L3{8, 0, 1}, L3{0, 8, 1}});
  ASSERT_GT(det3(sliver[0], sliver[1], sliver[2], sliver[3]), 0);
  const double m = min_dihedral_deg(sliver);
  ASSERT_LT(m, 15.0);
  EXPECT_FALSE(QualityRule(15).dihedral_ok(sliver));
  EXPECT_FALSE(QualityRule(m + 0.01).dihedral_ok(sliver));
  EXPECT_TRUE(QualityRule(m - 0.01).dihedral_ok(sliver));
}

TEST(QualityRule, AgreesWithAnIndependentMinimumDihedralOnRandomTetrahedra) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(0, 9);
  int checked = 0, accepted = 0, rejected = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    Tet t;
    for (auto& p : t) p = {coord(rng), coord(rng), coord(rng)};
    if (det3(t[0], t[1], t[2], t[3]) == 0) continue;
    t = positive(t);
    const double m = min_dihedral_deg(t);
    for (double angle : {5.0, 10.0, 15.0, 19.47, 30.0, 45.0, 60.0}) {
      const double threshold = angle + 1e-6;
      if (std::abs(m - threshold) < 1e-7) continue;  // too close to decide in doubles here
      const bool ok = QualityRule(angle).dihedral_ok(t);
      EXPECT_EQ(ok, m >= threshold) << "min dihedral " << m << " angle " << angle;
      ++checked;
      (ok ? accepted : rejected)++;
    }
  }
  EXPECT_GT(checked, 10000);
  EXPECT_GT(accepted, 1000);
  EXPECT_GT(rejected, 1000);
}

TEST(QualityRule, Orient64SignAgreesWithGeometry) {
  const Tet unit{L3{0, 0, 0}, L3{1, 0, 0}, L3{0, 1, 0}, L3{0, 0, 1}};  // right-handed: 6 * (1/6)
  EXPECT_EQ(orient64(unit), 1);
  EXPECT_EQ(orient64({unit[1], unit[0], unit[2], unit[3]}), -1);  // odd permutation
  EXPECT_EQ(orient64({unit[1], unit[2], unit[0], unit[3]}), 1);   // even permutation
  EXPECT_EQ(orient64({unit[0], unit[1], unit[3], unit[2]}), -1);
  EXPECT_EQ(orient64({L3{0, 0, 0}, L3{1, 0, 0}, L3{0, 1, 0}, L3{1, 1, 0}}), 0);  // coplanar
  EXPECT_EQ(orient64({L3{0, 0, 0}, L3{1, 1, 1}, L3{2, 2, 2}, L3{5, -1, 3}}), 0);  // three collinear
  // Scaling by k multiplies the volume by k^3; translation keeps it.
  EXPECT_EQ(orient64({L3{0, 0, 0}, L3{5, 0, 0}, L3{0, 5, 0}, L3{0, 0, 5}}), 125);
  EXPECT_EQ(orient64({L3{100, -7, 3}, L3{101, -7, 3}, L3{100, -6, 3}, L3{100, -7, 4}}), 1);
  // Above the plane z = 0 of a counter-clockwise triangle: positive; below: negative.
  const L3 p{0, 0, 0}, q{6, 0, 0}, r{0, 6, 0};
  EXPECT_GT(orient64({p, q, r, L3{1, 1, 3}}), 0);
  EXPECT_LT(orient64({p, q, r, L3{1, 1, -3}}), 0);
  // Against the homogeneous 4x4 determinant on random tetrahedra up to 2^13 apart.
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> coord(-4000, 4000);
  for (int trial = 0; trial < 2000; ++trial) {
    Tet t;
    for (auto& x : t) x = {coord(rng), coord(rng), coord(rng)};
    EXPECT_EQ(orient64(t), -det4_homogeneous(t));
  }
}

TEST(QualityRule, SmallMeansDifferencesBelowTwoToThe13) {
  EXPECT_TRUE(QualityRule::small({L3{0, 0, 0}, L3{8191, 0, 0}, L3{0, -8191, 0}, L3{0, 0, 8191}}));
  EXPECT_FALSE(QualityRule::small({L3{0, 0, 0}, L3{8192, 0, 0}, L3{0, 1, 0}, L3{0, 0, 1}}));
  EXPECT_FALSE(QualityRule::small({L3{0, 0, 0}, L3{1, 0, 0}, L3{0, 1, 0}, L3{0, 0, -8192}}));
}

TEST(QualityRule, MovedTetsOkAcceptsACollapseToAGoodResult) {
  // a (the centre) -> b0: a's tetrahedra on b0 vanish, the others become the
  // six Kuhn tetrahedra, whose min dihedral angle is exactly 45°.
  auto s = split_cube({1, 1, 1, 1, 1, 1}, {1, 1, 1, 1, 1, 1});
  Star a;
  a.build_tets(*s, kIdA);
  ASSERT_EQ(a.tets.size(), 12u);
  for (double angle : {15.0, 30.0, 44.9}) {
    std::int32_t hint = -1;
    EXPECT_TRUE(moved_tets_ok(*s, a, kIdB0, QualityRule(angle), hint)) << angle;
  }
  std::int32_t hint = -1;
  EXPECT_FALSE(moved_tets_ok(*s, a, kIdB0, QualityRule(45.5), hint));
  EXPECT_GE(hint, 0);
  // a -> r0 flattens (b0, r0, r1, r2) onto the plane z = 0.
  hint = -1;
  EXPECT_FALSE(moved_tets_ok(*s, a, ring_id(0), QualityRule(1), hint));
  ASSERT_GE(hint, 0);
  EXPECT_TRUE(s->has(hint, kIdA));
  EXPECT_FALSE(s->has(hint, ring_id(0)));
}

TEST(QualityRule, MovedTetsOkRejectsAFlipAndRemembersItInTheHint) {
  // Moving the centre to x = (3, 1, -1), below the cube's face z = 0, inverts
  // exactly the two lower tetrahedra on that face (L0, L1) and no other.
  const L3 x{3, 1, -1};
  auto s = split_cube({1, 1, 1, 1, 1, 1}, {1, 1, 1, 1, 1, 1}, {x});
  const std::int32_t ix = 9;
  ASSERT_EQ(s->pts[static_cast<std::size_t>(ix)], x);
  Star a;
  a.build_tets(*s, kIdA);
  std::vector<std::int32_t> failing, passing;
  for (auto t : a.tets) {
    Tet p;
    for (int k = 0; k < 4; ++k) {
      const auto v = s->tets[static_cast<std::size_t>(t)][static_cast<std::size_t>(k)];
      p[static_cast<std::size_t>(k)] = s->pts[static_cast<std::size_t>(v == kIdA ? ix : v)];
    }
    const auto d = det3(p[0], p[1], p[2], p[3]);
    if (d <= 0) failing.push_back(t);
    else if (min_dihedral_deg(p) > 2) passing.push_back(t);
  }
  std::sort(failing.begin(), failing.end());
  std::vector<std::int32_t> expect{tet_id(*s, {kIdB0, kIdA, ring_id(0), ring_id(1)}), tet_id(*s, {kIdB0, kIdA, ring_id(1), ring_id(2)})};
  std::sort(expect.begin(), expect.end());
  ASSERT_EQ(failing, expect);
  ASSERT_FALSE(passing.empty());
  const QualityRule q(1);
  auto is_failing = [&](std::int32_t h) { return std::find(failing.begin(), failing.end(), h) != failing.end(); };

  std::int32_t hint = -1;
  EXPECT_FALSE(moved_tets_ok(*s, a, ix, q, hint));
  EXPECT_TRUE(is_failing(hint)) << hint;  // set to the one that failed

  hint = failing[1];  // tried first: it fails, so it stays
  EXPECT_FALSE(moved_tets_ok(*s, a, ix, q, hint));
  EXPECT_EQ(hint, failing[1]);

  hint = passing[0];  // a hint that passes does not hide the failures
  EXPECT_FALSE(moved_tets_ok(*s, a, ix, q, hint));
  EXPECT_TRUE(is_failing(hint)) << hint;
}

TEST(QualityRule, MovedTetsOkIgnoresHintsOutsideTheMovingTetrahedra) {
  // The answer depends on a's alive tetrahedra without b only: a hint that
  // names a tetrahedron on b (which vanishes), a dead one, or one without a
  // must not change an acceptance.
  const L3 x{3, 1, -1};
  auto pts = cube_points();
  pts.push_back(x);
  const std::int32_t ix = 9;
  // D = (a, r0, r1, x), ordered so that with a -> b0 it would be inverted;
  // E = D with b0 in a's place, a real (inverted) tetrahedron without a;
  // F = (c, r0, r1, x), inverted, holding neither a nor b0.
  Cell d{kIdA, ring_id(0), ring_id(1), ix};
  {
    auto P = [&](std::int32_t v) { return pts[static_cast<std::size_t>(v == kIdA ? kIdB0 : v)]; };
    if (det3(P(d[0]), P(d[1]), P(d[2]), P(d[3])) > 0) std::swap(d[2], d[3]);
    ASSERT_LT(det3(P(d[0]), P(d[1]), P(d[2]), P(d[3])), 0);
  }
  Cell e = d;
  e[0] = kIdB0;
  Cell g{kIdC, ring_id(0), ring_id(1), ix};
  if (det3(pts[static_cast<std::size_t>(g[0])], pts[static_cast<std::size_t>(g[1])], pts[static_cast<std::size_t>(g[2])],
           pts[static_cast<std::size_t>(g[3])]) > 0)
    std::swap(g[2], g[3]);
  std::vector<Cell> tets;
  std::vector<std::int32_t> labels;
  for (int k = 0; k < 6; ++k) tets.push_back(orient_cell(pts, {kIdB0, kIdA, ring_id(k), ring_id(k + 1)}));
  for (int k = 0; k < 6; ++k) tets.push_back(orient_cell(pts, {kIdA, kIdC, ring_id(k), ring_id(k + 1)}));
  tets.push_back(d);
  tets.push_back(e);
  tets.push_back(g);
  labels.assign(tets.size(), 1);
  auto s = make_state(pts, tets, labels);
  const std::int32_t id_d = 12, id_e = 13, id_f = 14;
  const QualityRule q(15);
  // Alive, D is one of a's tetrahedra and makes the collapse fail: the control.
  {
    Star a;
    a.build_tets(*s, kIdA);
    std::int32_t hint = -1;
    EXPECT_FALSE(moved_tets_ok(*s, a, kIdB0, q, hint));
    EXPECT_EQ(hint, id_d);
    // The driver's early test refuses on D without a's star, and
    // moved_tets_ok told it was asked still finds the failure itself.
    EXPECT_TRUE(remembered_tet_refuses(*s, kIdA, kIdB0, q, id_d));
    for (std::int32_t h : {-1, id_e, id_f}) {
      EXPECT_FALSE(remembered_tet_refuses(*s, kIdA, kIdB0, q, h)) << "hint " << h;
      std::int32_t told = h;
      EXPECT_FALSE(moved_tets_ok(*s, a, kIdB0, q, told, true)) << "hint " << h;
      EXPECT_EQ(told, id_d);
    }
  }
  s->alive[static_cast<std::size_t>(id_d)] = 0;
  Star a;
  a.build_tets(*s, kIdA);
  ASSERT_EQ(a.tets.size(), 12u);
  for (std::int32_t h : {-1, id_d, id_e, id_f, tet_id(*s, {kIdB0, kIdA, ring_id(0), ring_id(1)})}) {
    std::int32_t hint = h;
    EXPECT_TRUE(moved_tets_ok(*s, a, kIdB0, q, hint)) << "hint " << h;
    // None of them is a moving tetrahedron that fails: the early test refuses none.
    EXPECT_FALSE(remembered_tet_refuses(*s, kIdA, kIdB0, q, h)) << "hint " << h;
    hint = h;
    EXPECT_TRUE(moved_tets_ok(*s, a, kIdB0, q, hint, true)) << "hint " << h;
  }
}

TEST(QualityRule, MovedTetsOkThrowsOnLeavesTooLargeForTheExactPredicates) {
  std::vector<L3> pts{{0, 0, 0}, {4, 0, 0}, {0, 4, 0}, {1, 1, 4}, {9000, 1, 4}};
  auto s = make_state(pts, {orient_cell(pts, {0, 1, 2, 3})}, {1});
  Star a;
  a.build_tets(*s, 3);
  std::int32_t hint = -1;
  EXPECT_THROW((void)moved_tets_ok(*s, a, 4, QualityRule(15), hint), Failure);
}

// ===========================================================================
// strata: classify, stratum_allows

namespace {
std::vector<std::int32_t> allowed_targets(const State& s, std::int32_t a, bool frozen) {
  const Star st = star_of(s, a);
  const Stratum sa = classify(s, st);
  std::vector<std::int32_t> out;
  for (std::int32_t b : {kIdB0, kIdC, ring_id(0), ring_id(1), ring_id(2), ring_id(3), ring_id(4), ring_id(5)})
    if (stratum_allows(s, st, b, sa, frozen)) out.push_back(b);
  return out;
}
std::vector<std::int32_t> ring_ids(std::initializer_list<int> ks) {
  std::vector<std::int32_t> v;
  for (int k : ks) v.push_back(ring_id(k));
  return v;
}
const std::vector<std::int32_t> kAllNeighbours{kIdB0, kIdC, ring_id(0), ring_id(1), ring_id(2), ring_id(3), ring_id(4), ring_id(5)};
}  // namespace

TEST(Strata, InteriorVertexMovesAnywhere) {
  auto s = split_cube({1, 1, 1, 1, 1, 1}, {1, 1, 1, 1, 1, 1});
  const Stratum sa = classify(*s, star_of(*s, kIdA));
  EXPECT_EQ(sa.kind, kInterior);
  EXPECT_EQ(sa.mats, std::vector<std::int32_t>{1});
  EXPECT_EQ(allowed_targets(*s, kIdA, false), kAllNeighbours);
  EXPECT_EQ(allowed_targets(*s, kIdA, true), kAllNeighbours);  // frozen: stays put unless interior
}

TEST(Strata, InterfaceVertexMovesOnlyAlongItsInterface) {
  // Material 1 below the hexagon (a, r_k, r_k+1), 2 above: the edges a-r_k lie
  // on the 1|2 interface, a-b0 inside 1, a-c inside 2.
  auto s = split_cube({1, 1, 1, 1, 1, 1}, {2, 2, 2, 2, 2, 2});
  const Stratum sa = classify(*s, star_of(*s, kIdA));
  EXPECT_EQ(sa.kind, kInterface);
  EXPECT_EQ(sa.mats, (std::vector<std::int32_t>{1, 2}));
  EXPECT_EQ(allowed_targets(*s, kIdA, false), ring_ids({0, 1, 2, 3, 4, 5}));
  EXPECT_TRUE(allowed_targets(*s, kIdA, true).empty());  // frozen
}

TEST(Strata, OuterBoundaryCountsAsAMaterial) {
  // Only the lower half: a lies on the outer boundary (the hexagon), whose
  // faces have the outside on one side.
  auto s = split_cube({1, 1, 1, 1, 1, 1}, {-1, -1, -1, -1, -1, -1});
  const Stratum sa = classify(*s, star_of(*s, kIdA));
  EXPECT_EQ(sa.kind, kInterface);
  EXPECT_EQ(sa.mats, (std::vector<std::int32_t>{kOutside, 1}));
  EXPECT_EQ(allowed_targets(*s, kIdA, false), ring_ids({0, 1, 2, 3, 4, 5}));
}

TEST(Strata, JunctionVertexMovesOnlyAlongItsCurve) {
  // Below the hexagon: 1 on the sectors k = 0..2, 3 on k = 3..5; above: 2.
  // The 1|2|3 curve through a is r0 - a - r3.
  auto s = split_cube({1, 1, 1, 3, 3, 3}, {2, 2, 2, 2, 2, 2});
  const Stratum sa = classify(*s, star_of(*s, kIdA));
  EXPECT_EQ(sa.kind, kJunction);
  EXPECT_EQ(sa.mats, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_EQ(allowed_targets(*s, kIdA, false), ring_ids({0, 3}));
  EXPECT_TRUE(allowed_targets(*s, kIdA, true).empty());  // frozen
}

TEST(Strata, CornerOfFourMaterialsNeverMoves) {
  auto s = split_cube({1, 1, 3, 3, 4, 4}, {2, 2, 2, 2, 2, 2});
  const Stratum sa = classify(*s, star_of(*s, kIdA));
  EXPECT_EQ(sa.kind, kFixed);
  EXPECT_EQ(sa.mats, (std::vector<std::int32_t>{1, 2, 3, 4}));
  EXPECT_TRUE(allowed_targets(*s, kIdA, false).empty());
}

TEST(Strata, InterfaceThatIsNotADiskAroundTheVertexNeverMoves) {
  // Material 2 in two lower sectors (0 and 3) that touch only along the edge
  // a-b0: the interface around a is two cones pinched at that edge.
  {
    auto s = split_cube({2, 1, 1, 2, 1, 1}, {1, 1, 1, 1, 1, 1});
    const Stratum sa = classify(*s, star_of(*s, kIdA));
    EXPECT_EQ(sa.kind, kFixed);
    EXPECT_EQ(sa.mats, (std::vector<std::int32_t>{1, 2}));
    EXPECT_TRUE(allowed_targets(*s, kIdA, false).empty());
  }
  // Material 2 in U0 and L3, which share only a: two separate interface fans.
  {
    auto s = split_cube({1, 1, 1, 2, 1, 1}, {2, 1, 1, 1, 1, 1});
    const Stratum sa = classify(*s, star_of(*s, kIdA));
    EXPECT_EQ(sa.kind, kFixed);
    EXPECT_TRUE(allowed_targets(*s, kIdA, false).empty());
  }
}

TEST(Strata, LabelsAroundEdge) {
  auto s = split_cube({1, 1, 1, 3, 3, 3}, {2, 2, 2, 2, 2, 2});
  const Star a = star_of(*s, kIdA);
  EXPECT_EQ(labels_around_edge(*s, ring_id(0), a), (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_EQ(labels_around_edge(*s, ring_id(1), a), (std::vector<std::int32_t>{1, 2}));
  EXPECT_EQ(labels_around_edge(*s, kIdB0, a), (std::vector<std::int32_t>{1, 3}));
  EXPECT_EQ(labels_around_edge(*s, kIdC, a), (std::vector<std::int32_t>{2}));
  // From b0's star: its edge to r0 lies on the cube's surface.
  const Star b0 = star_of(*s, kIdB0);
  EXPECT_EQ(labels_around_edge(*s, ring_id(0), b0), (std::vector<std::int32_t>{kOutside, 1, 3}));
}

// ===========================================================================
// link_conditions: tet_link_ok, surface_link_ok, region_link_ok,
// interfaces_stay_apart, junction_curve_ok, boundary_links_ok

namespace {

// A brute-force link condition (the test's own): a pure complex by its top
// simplices (sorted, kOmega allowed); Lk(sigma) = every non-empty face of a
// top simplex holding sigma, minus sigma; the condition is
// Lk(a) ∩ Lk(b) = Lk(ab).
using Simp = std::array<std::int32_t, 3>;  // sorted, padded with INT32_MAX
struct Complex {
  std::vector<std::vector<std::int32_t>> tops;
  std::map<std::int32_t, std::vector<std::size_t>> of;
  void add(std::vector<std::int32_t> t) {
    std::sort(t.begin(), t.end());
    for (auto v : t) of[v].push_back(tops.size());
    tops.push_back(std::move(t));
  }
  std::vector<Simp> link(const std::vector<std::int32_t>& sigma) const {
    std::vector<Simp> out;
    auto it = of.find(sigma[0]);
    if (it == of.end()) return out;
    for (auto i : it->second) {
      const auto& t = tops[i];
      bool all = true;
      for (auto v : sigma) all &= std::find(t.begin(), t.end(), v) != t.end();
      if (!all) continue;
      std::vector<std::int32_t> rest;
      for (auto v : t)
        if (std::find(sigma.begin(), sigma.end(), v) == sigma.end()) rest.push_back(v);
      const int n = static_cast<int>(rest.size());
      for (int m = 1; m < (1 << n); ++m) {
        Simp x{INT32_MAX, INT32_MAX, INT32_MAX};
        int k = 0;
        for (int j = 0; j < n; ++j)
          if ((m >> j) & 1) x[static_cast<std::size_t>(k++)] = rest[static_cast<std::size_t>(j)];
        out.push_back(x);
      }
    }
    sort_unique(out);
    return out;
  }
  bool link_condition(std::int32_t a, std::int32_t b) const {
    const auto la = link({a}), lb = link({b}), lab = link({a, b});
    std::vector<Simp> common;
    std::set_intersection(la.begin(), la.end(), lb.begin(), lb.end(), std::back_inserter(common));
    return common == lab;
  }
};

// Every face (sorted triple) of the alive tetrahedra with the labels on its
// sides (kOutside when it has one tetrahedron).
std::map<Simp, std::vector<std::int32_t>> face_labels(const State& s) {
  std::map<Simp, std::vector<std::int32_t>> f;
  for (std::size_t t = 0; t < s.tets.size(); ++t) {
    if (!s.alive[t]) continue;
    const auto& c = s.tets[t];
    for (int skip = 0; skip < 4; ++skip) {
      Simp k{};
      int n = 0;
      for (int j = 0; j < 4; ++j)
        if (j != skip) k[static_cast<std::size_t>(n++)] = c[static_cast<std::size_t>(j)];
      std::sort(k.begin(), k.end());
      f[k].push_back(s.lab[t]);
    }
  }
  for (auto& [k, l] : f)
    if (l.size() == 1) l.push_back(kOutside);
  return f;
}

// K* = the tetrahedra plus omega coned over the boundary faces.
Complex tet_complex(const State& s) {
  Complex K;
  for (std::size_t t = 0; t < s.tets.size(); ++t)
    if (s.alive[t]) K.add({s.tets[t].begin(), s.tets[t].end()});
  for (const auto& [k, l] : face_labels(s))
    if (l[1] == kOutside) K.add({kOmega, k[0], k[1], k[2]});
  return K;
}

// S* = the faces whose label pair `in` selects, plus omega coned over S's
// boundary edges (edges of one S triangle).
Complex surface_complex(const State& s, const std::function<bool(std::int32_t, std::int32_t)>& in) {
  Complex S;
  std::map<std::pair<std::int32_t, std::int32_t>, int> edges;
  for (const auto& [k, l] : face_labels(s))
    if (l[0] != l[1] && in(l[0], l[1])) {
      S.add({k[0], k[1], k[2]});
      ++edges[{k[0], k[1]}], ++edges[{k[0], k[2]}], ++edges[{k[1], k[2]}];
    }
  for (const auto& [e, n] : edges)
    if (n == 1) S.add({kOmega, e.first, e.second});
  return S;
}

std::vector<std::pair<std::int32_t, std::int32_t>> all_edges(const State& s) {
  std::vector<std::pair<std::int32_t, std::int32_t>> e;
  for (std::size_t t = 0; t < s.tets.size(); ++t)
    if (s.alive[t])
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) {
          const auto x = s.tets[t][static_cast<std::size_t>(i)], y = s.tets[t][static_cast<std::size_t>(j)];
          e.emplace_back(std::min(x, y), std::max(x, y));
        }
  sort_unique(e);
  return e;
}

bool tet_link(const State& s, std::int32_t a, std::int32_t b) {
  LinkScratch w;
  return tet_link_ok(s, star_of(s, a), star_of(s, b), w);
}

// Blocky random labels 0..3 (0: background, not meshed) on blocks of 2
// voxels in a 12^3 image: many interfaces, junction curves, corners, the
// outer boundary, and their pinches.
Image3 blocky_random_image(unsigned seed = 11, int n = 12, int bs = 2) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pick(0, 3);
  const int m = (n + bs - 1) / bs;
  std::vector<Label> block(static_cast<std::size_t>(m * m * m));
  for (auto& b : block) b = static_cast<Label>(pick(rng));
  return image_of(n, [&](int x, int y, int z) { return block[static_cast<std::size_t>(x / bs + m * (y / bs + m * (z / bs)))]; });
}

}  // namespace

TEST(LinkConditions, TetLinkAcceptsABoundaryEdgeOfTheCube) {
  auto s = kuhn_cube();
  EXPECT_TRUE(tet_link(*s, kIdB0, ring_id(0)));
  EXPECT_TRUE(tet_link(*s, ring_id(0), kIdB0));
  EXPECT_TRUE(tet_complex(*s).link_condition(kIdB0, ring_id(0)));
}

TEST(LinkConditions, TetLinkRejectsTheInteriorDiagonalOfTheCube) {
  // b0 and c both lie on the boundary, the edge between them does not: omega
  // is in Lk(b0) and Lk(c) but not in Lk(b0 c) (the collapse would pinch).
  auto s = kuhn_cube();
  EXPECT_FALSE(tet_link(*s, kIdB0, kIdC));
  EXPECT_FALSE(tet_link(*s, kIdC, kIdB0));
  EXPECT_FALSE(tet_complex(*s).link_condition(kIdB0, kIdC));
}

TEST(LinkConditions, TetLinkAcceptsTheSplitDiagonal) {
  auto s = split_cube({1, 1, 1, 1, 1, 1}, {1, 1, 1, 1, 1, 1});
  EXPECT_TRUE(tet_link(*s, kIdA, kIdB0));
  EXPECT_TRUE(tet_link(*s, kIdB0, kIdA));
  EXPECT_TRUE(tet_link(*s, kIdA, ring_id(0)));
}

TEST(LinkConditions, TetLinkRejectsASharedLinkVertexOutsideTheEdgeLink) {
  // Two extra tetrahedra outside the cube, X1 on b0 and X2 on r0, share the
  // vertex x: x is in Lk(b0) and Lk(r0) but b0 r0 x is no triangle.
  const std::vector<L3> extra{{2, -6, 2}, {-1, -2, 0}, {0, -2, 2}, {5, -2, 0}, {4, -2, 2}};
  const std::int32_t x = 9, y1 = 10, y2 = 11, y3 = 12, y4 = 13;
  auto pts = cube_points();
  pts.insert(pts.end(), extra.begin(), extra.end());
  const Cell x1 = orient_cell(pts, {kIdB0, x, y1, y2}), x2 = orient_cell(pts, {ring_id(0), x, y3, y4});
  {
    auto s = kuhn_cube(extra, {x1, x2});
    EXPECT_FALSE(tet_link(*s, kIdB0, ring_id(0)));
    EXPECT_FALSE(tet_link(*s, ring_id(0), kIdB0));
    EXPECT_FALSE(tet_complex(*s).link_condition(kIdB0, ring_id(0)));
  }
  {
    auto s = kuhn_cube(extra, {x1});  // X1 alone: x is in Lk(b0) only
    EXPECT_TRUE(tet_link(*s, kIdB0, ring_id(0)));
    EXPECT_TRUE(tet_link(*s, ring_id(0), kIdB0));
  }
}

TEST(LinkConditions, TetLinkRejectsACommonTriangleOfTheLinks) {
  // The boundary of a 4-simplex (abstract: the link condition is
  // combinatorial): Lk(ab) is the triangle's boundary x-y-z, Lk(a) and Lk(b)
  // share its vertices and edges but also the triangle xyz itself.
  const std::int32_t a = 0, b = 1, x = 2, y = 3, z = 4;
  const std::vector<L3> pts{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  auto s = make_state(pts, {{a, b, x, y}, {a, b, x, z}, {a, b, y, z}, {a, x, y, z}, {b, x, y, z}}, {1, 1, 1, 1, 1});
  ASSERT_FALSE(tet_complex(*s).link_condition(a, b));
  EXPECT_FALSE(tet_link(*s, a, b));
  EXPECT_FALSE(tet_link(*s, b, a));
}

TEST(LinkConditions, TetLinkRejectsACommonEdgeOutsideTheEdgeLink) {
  // Abstract complex: Lk(ab) = {x, y, u, omega} with edges xu, yu, x-omega,
  // y-omega (tetrahedra abxu, abyu). The triangles axy and bxy are interior
  // faces of tetrahedra with different fourth vertices (p, p' and q, q'), and
  // the faces axu, ayu, bxu, byu are covered by tetrahedra on new vertices, so
  // the links have the same common vertices as Lk(ab) and share no triangle,
  // but share the edge xy (and u-omega), which Lk(ab) lacks.
  const std::int32_t a = 0, b = 1, x = 2, y = 3, u = 4, p = 5, p2 = 6, q = 7, q2 = 8, g1 = 9, g2 = 10, h1 = 11, h2 = 12;
  std::vector<L3> pts;
  for (int i = 0; i < 13; ++i) pts.push_back({i, i * i, i * i * i});
  std::vector<Cell> tets{{a, b, x, u}, {a, b, y, u}, {a, x, y, p}, {a, x, y, p2}, {b, x, y, q}, {b, x, y, q2},
                         {a, x, u, g1}, {a, y, u, g2}, {b, x, u, h1}, {b, y, u, h2}};
  auto s = make_state(pts, tets, std::vector<std::int32_t>(tets.size(), 1));
  const Complex K = tet_complex(*s);
  ASSERT_FALSE(K.link_condition(a, b));
  {
    // The premises: common vertices exactly Lk(ab)'s, no common triangle.
    const auto la = K.link({a}), lb = K.link({b}), lab = K.link({a, b});
    std::vector<Simp> common;
    std::set_intersection(la.begin(), la.end(), lb.begin(), lb.end(), std::back_inserter(common));
    auto dim = [](const Simp& t) { return (t[1] != INT32_MAX) + (t[2] != INT32_MAX); };
    std::vector<Simp> cv, abv;
    for (const auto& t : common) {
      if (dim(t) == 0) cv.push_back(t);
      EXPECT_LT(dim(t), 2) << "common triangle";
    }
    for (const auto& t : lab)
      if (dim(t) == 0) abv.push_back(t);
    ASSERT_EQ(cv, abv);
  }
  EXPECT_FALSE(tet_link(*s, a, b));
  EXPECT_FALSE(tet_link(*s, b, a));
}

namespace {
// Every edge of s, both directions: tet_link_ok against the brute-force
// condition in K*, surface_link_ok against it in S* for all interfaces
// together and for single pairs of materials.
void expect_links_agree_with_brute_force(const State& s, std::size_t min_edges) {
  const Complex K = tet_complex(s);
  const Complex all_interfaces = surface_complex(s, [](std::int32_t, std::int32_t) { return true; });
  const std::vector<Key2> pairs{{1, 2}, {1, 3}, {kOutside, 2}};
  std::vector<Complex> pair_complex;
  for (const auto& pr : pairs) pair_complex.push_back(surface_complex(s, [&](std::int32_t x, std::int32_t y) { return k2(x, y) == pr; }));
  auto in_all = [](const Face& fc) { return fc.l0 != fc.l1; };
  LinkScratch w;
  int tet_yes = 0, tet_no = 0, surf_yes = 0, pair_yes = 0, pair_no = 0;
  const auto edges = all_edges(s);
  ASSERT_GT(edges.size(), min_edges);
  for (const auto& [x, y] : edges) {
    const Star sx = star_of(s, x), sy = star_of(s, y);
    const bool want = K.link_condition(x, y);
    EXPECT_EQ(tet_link_ok(s, sx, sy, w), want) << x << "->" << y;
    EXPECT_EQ(tet_link_ok(s, sy, sx, w), want) << y << "->" << x;
    (want ? tet_yes : tet_no)++;
    const bool want_s = all_interfaces.link_condition(x, y);
    EXPECT_EQ(surface_link_ok(sx, sy, in_all, w), want_s) << x << "->" << y;
    EXPECT_EQ(surface_link_ok(sy, sx, in_all, w), want_s) << y << "->" << x;
    surf_yes += want_s && all_interfaces.of.count(x) && all_interfaces.of.count(y);
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const Key2 pr = pairs[i];
      auto in_pair = [&](const Face& fc) { return fc.l0 != fc.l1 && k2(fc.l0, fc.l1) == pr; };
      const bool want_p = pair_complex[i].link_condition(x, y);
      EXPECT_EQ(surface_link_ok(sx, sy, in_pair, w), want_p) << x << "->" << y;
      EXPECT_EQ(surface_link_ok(sy, sx, in_pair, w), want_p) << y << "->" << x;
      if (pair_complex[i].of.count(x) && pair_complex[i].of.count(y)) (want_p ? pair_yes : pair_no)++;
    }
  }
  // Both answers occur, so the comparison means something. (A filled mesh
  // satisfies the condition on all interfaces together everywhere; single
  // pairs have boundaries at the junction curves, where it fails.)
  EXPECT_GT(tet_yes, 1000);
  EXPECT_GT(tet_no, 10);
  EXPECT_GT(surf_yes, 500);
  EXPECT_GT(pair_yes, 200);
  EXPECT_GT(pair_no, 50);
}
}  // namespace

TEST(LinkConditions, TetAndSurfaceLinksAgreeWithBruteForceOnAFilledMesh) {
  auto f = fill_image(blocky_random_image(), 1.0);
  expect_links_agree_with_brute_force(*f->s, 5000);
}

TEST(LinkConditions, TetAndSurfaceLinksAgreeWithBruteForceOnADecimatedMesh) {
  // After decimation most remaining edges are ones some rule refused: many
  // more of them fail the link conditions.
  auto f = fill_image(blocky_random_image(), 1.0, true);
  expect_links_agree_with_brute_force(*f->s, 1000);
}

// The driver's early quality test (remembered_tet_refuses, before a's star
// is built) against moved_tets_ok, on every edge of a filled and of a
// decimated mesh, both directions, hints from a's star, b's star and
// random ids: it refuses only what moved_tets_ok refuses, and moved_tets_ok
// told the hint was asked answers as without a hint.
TEST(QualityRule, TheEarlyTestRefusesOnlyWhatTheRuleRefuses) {
  for (bool decimated : {false, true}) {
    auto f = fill_image(blocky_random_image(), 1.0, decimated);
    const State& s = *f->s;
    const QualityRule q(15);
    std::mt19937 rng(3);
    std::uniform_int_distribution<std::int32_t> any(-1, static_cast<std::int32_t>(s.tets.size()) - 1);
    int early = 0, refused = 0, accepted = 0;
    for (const auto& [x, y] : all_edges(s))
      for (int dir = 0; dir < 2; ++dir) {
        const std::int32_t a = dir ? y : x, b = dir ? x : y;
        const Star sa = star_of(s, a), sb = star_of(s, b);
        std::int32_t none = -1;
        const bool want = moved_tets_ok(s, sa, b, q, none);
        (want ? accepted : refused)++;
        std::vector<std::int32_t> hints{any(rng), any(rng)};
        for (auto t : sa.tets) hints.push_back(t);
        hints.push_back(sb.tets.empty() ? -1 : sb.tets[0]);
        for (auto h : hints) {
          const bool refuses = remembered_tet_refuses(s, a, b, q, h);
          early += refuses;
          if (refuses) {
            EXPECT_FALSE(want) << a << "->" << b << " hint " << h;
            continue;
          }
          std::int32_t told = h;
          EXPECT_EQ(moved_tets_ok(s, sa, b, q, told, true), want) << a << "->" << b << " hint " << h;
        }
      }
    EXPECT_GT(accepted, 100) << decimated;
    EXPECT_GT(refused, 1000) << decimated;
    EXPECT_GT(early, 1000) << decimated;
  }
}

TEST(LinkConditions, BoundaryLinksAgreeWithTheirDefinitionOnADecimatedMesh) {
  // For every collapse of a boundary vertex that its stratum allows, in both
  // directions, boundary_links_ok against its definition assembled from the
  // brute-force link conditions: the link condition on every pair's
  // interface among a's materials, on each material's region and on each
  // material's whole boundary; no vanishing tetrahedron with other labels
  // across both its faces off ab; on a junction curve, no common curve
  // neighbour. (This also checks the header's claim that with two materials
  // one surface condition covers the three complexes.)
  // One-voxel random labels on 14^3, decimated: among the collapses refused
  // here some are refused by the pair interfaces alone, some by the regions
  // alone (so dropping either clause would show).
  auto f = fill_image(blocky_random_image(8, 14, 1), 1.0, true);
  const State& s = *f->s;
  const auto faces = face_labels(s);
  std::map<Key2, Complex> pair_c;
  std::map<std::int32_t, Complex> region_c, mat_boundary_c;
  const std::vector<std::int32_t> mats{kOutside, 1, 2, 3};
  for (auto x : mats)
    for (auto y : mats)
      if (x < y) pair_c[{x, y}] = surface_complex(s, [&](std::int32_t l0, std::int32_t l1) { return k2(l0, l1) == Key2{x, y}; });
  for (std::int32_t L : {1, 2, 3}) {
    mat_boundary_c[L] = surface_complex(s, [&](std::int32_t l0, std::int32_t l1) { return l0 == L || l1 == L; });
    Complex R;
    std::map<Simp, int> n;
    for (std::size_t t = 0; t < s.tets.size(); ++t)
      if (s.lab[t] == L) {
        R.add({s.tets[t].begin(), s.tets[t].end()});
        for (int skip = 0; skip < 4; ++skip) {
          Simp k{};
          int m = 0;
          for (int j = 0; j < 4; ++j)
            if (j != skip) k[static_cast<std::size_t>(m++)] = s.tets[t][static_cast<std::size_t>(j)];
          std::sort(k.begin(), k.end());
          ++n[k];
        }
      }
    for (const auto& [k, c] : n)
      if (c == 1) R.add({kOmega, k[0], k[1], k[2]});
    region_c[L] = std::move(R);
  }
  std::map<Key2, std::vector<std::int32_t>> edge_labels;  // labels around each edge, kOutside on the boundary
  for (const auto& [k, ls] : faces)
    for (auto e : {k2(k[0], k[1]), k2(k[0], k[2]), k2(k[1], k[2])}) edge_labels[e].insert(edge_labels[e].end(), ls.begin(), ls.end());
  for (auto& [e, l] : edge_labels) sort_unique(l);
  auto labels_around = [&](std::int32_t a, std::int32_t b) { return edge_labels.at(k2(a, b)); };
  auto other_side = [&](Simp k, std::int32_t label) {
    std::sort(k.begin(), k.end());
    const auto& ls = faces.at(k);
    return ls[0] == label ? ls[1] : ls[0];
  };
  std::vector<std::vector<std::int32_t>> nbrs(s.pts.size());
  for (const auto& [x, y] : all_edges(s)) nbrs[static_cast<std::size_t>(x)].push_back(y), nbrs[static_cast<std::size_t>(y)].push_back(x);
  LinkScratch w;
  int checked = 0, rejected = 0;
  std::map<std::string, int> sole;  // clause -> collapses it alone rejects
  for (std::int32_t a = 0; a < static_cast<std::int32_t>(s.pts.size()); ++a) {
    const Star sa = star_of(s, a);
    const Stratum st = classify(s, sa);
    if (st.kind != kInterface && st.kind != kJunction) continue;
    for (std::int32_t b : nbrs[static_cast<std::size_t>(a)]) {
      if (!stratum_allows(s, sa, b, st, false)) continue;
      const Star sb = star_of(s, b);
      std::map<std::string, bool> ok;
      bool pairs = true, regions = true, bounds = true, apart = true, curve = true;
      for (std::size_t i = 0; i < st.mats.size(); ++i)
        for (std::size_t j = i + 1; j < st.mats.size(); ++j) pairs &= pair_c.at({st.mats[i], st.mats[j]}).link_condition(a, b);
      for (auto L : st.mats)
        if (L != kOutside) regions &= region_c.at(L).link_condition(a, b), bounds &= mat_boundary_c.at(L).link_condition(a, b);
      for (auto t : sa.tets) {
        if (!s.has(t, b)) continue;
        const auto o = off_edge(s.tets[static_cast<std::size_t>(t)], a, b);
        const auto l = s.lab[static_cast<std::size_t>(t)];
        apart &= other_side({a, o[0], o[1]}, l) == l || other_side({b, o[0], o[1]}, l) == l;
      }
      if (st.kind == kJunction)
        for (auto x : nbrs[static_cast<std::size_t>(a)])
          if (x != b && labels_around(a, x) == st.mats &&
              std::find(nbrs[static_cast<std::size_t>(b)].begin(), nbrs[static_cast<std::size_t>(b)].end(), x) != nbrs[static_cast<std::size_t>(b)].end() &&
              labels_around(b, x) == st.mats)
            curve = false;
      ok["pair interfaces"] = pairs, ok["regions"] = regions, ok["material boundaries"] = bounds, ok["apart"] = apart, ok["junction curve"] = curve;
      bool want = true;
      int failing = 0;
      std::string which;
      for (const auto& [k, v] : ok)
        if (!v) want = false, ++failing, which = k;
      if (failing == 1) ++sole[which];
      EXPECT_EQ(boundary_links_ok(s, sa, sb, st, w), want) << a << "->" << b << " pairs " << pairs << " regions " << regions
                                                            << " bounds " << bounds << " apart " << apart << " curve " << curve;
      ++checked;
      rejected += !want;
    }
  }
  EXPECT_GT(checked, 1500);
  EXPECT_GT(rejected, 20);
  EXPECT_GT(sole["pair interfaces"], 0);
  EXPECT_GT(sole["regions"], 0);
}

TEST(LinkConditions, BoundaryLinksAcceptAMoveAlongALargeInterface) {
  // Material 2 in the cubes [2,6]^3 of a 4^3 Freudenthal grid, 1 around it.
  // a, the centre of the blob's bottom face, moves to its neighbour b on that
  // face: the interface is a sphere of many triangles, nothing pinches.
  auto s = freudenthal(4, [](int i, int j, int k, int) { return i >= 1 && i <= 2 && j >= 1 && j <= 2 && k >= 1 && k <= 2 ? 2 : 1; });
  const std::int32_t a = vid(*s, {4, 4, 2}), b = vid(*s, {2, 4, 2});
  const Star sa = star_of(*s, a), sb = star_of(*s, b);
  const Stratum st = classify(*s, sa);
  ASSERT_EQ(st.kind, kInterface);
  ASSERT_TRUE(stratum_allows(*s, sa, b, st, false));
  ASSERT_TRUE(tet_link(*s, a, b));
  LinkScratch w;
  EXPECT_TRUE(surface_link_ok(sa, sb, [](const Face& f) { return f.l0 != f.l1; }, w));
  EXPECT_TRUE(region_link_ok(*s, sa, sb, 1, w));
  EXPECT_TRUE(region_link_ok(*s, sa, sb, 2, w));
  EXPECT_TRUE(interfaces_stay_apart(*s, sa, sb));
  EXPECT_TRUE(boundary_links_ok(*s, sa, sb, st, w));
}

TEST(LinkConditions, BoundaryLinksRejectCollapsingAOneTetrahedronInclusion) {
  // Material 2 is a single tetrahedron (2,2,2) (4,2,2) (4,4,2) (4,4,4) inside
  // material 1: its interface is a sphere of four triangles, which collapsing
  // any of its edges destroys. The stratum rule and the tetrahedral link
  // condition both allow the collapse; the interface complexes must not.
  auto s = freudenthal(4, [](int i, int j, int k, int p) { return i == 1 && j == 1 && k == 1 && p == 0 ? 2 : 1; });
  const std::int32_t a = vid(*s, {2, 2, 2}), b = vid(*s, {4, 2, 2});
  ASSERT_EQ(std::count(s->lab.begin(), s->lab.end(), 2), 1);
  ASSERT_TRUE(s->has(static_cast<std::int32_t>(std::find(s->lab.begin(), s->lab.end(), 2) - s->lab.begin()), a));
  const Star sa = star_of(*s, a), sb = star_of(*s, b);
  const Stratum st = classify(*s, sa);
  ASSERT_EQ(st.kind, kInterface);
  ASSERT_TRUE(stratum_allows(*s, sa, b, st, false));
  ASSERT_TRUE(tet_link(*s, a, b));
  LinkScratch w;
  EXPECT_FALSE(surface_link_ok(sa, sb, [](const Face& f) { return f.l0 != f.l1; }, w));
  EXPECT_FALSE(region_link_ok(*s, sa, sb, 2, w));
  EXPECT_FALSE(interfaces_stay_apart(*s, sa, sb));
  EXPECT_FALSE(boundary_links_ok(*s, sa, sb, st, w));
}

TEST(LinkConditions, JunctionMoveAlongAStraightCurveIsAccepted) {
  // 1 for x < 4 and y < 4, 2 for x < 4 and y > 4, 3 for x > 4: the 1|2|3 curve
  // is the line x = y = 4; a = (4,4,4) moves along it to (4,4,6).
  auto s = freudenthal(4, [](int i, int j, int, int) { return i < 2 ? (j < 2 ? 1 : 2) : 3; });
  const std::int32_t a = vid(*s, {4, 4, 4}), b = vid(*s, {4, 4, 6});
  const Star sa = star_of(*s, a), sb = star_of(*s, b);
  const Stratum st = classify(*s, sa);
  ASSERT_EQ(st.kind, kJunction);
  ASSERT_TRUE(stratum_allows(*s, sa, b, st, false));
  ASSERT_TRUE(tet_link(*s, a, b));
  LinkScratch w;
  EXPECT_TRUE(junction_curve_ok(*s, sa, sb, st));
  EXPECT_TRUE(boundary_links_ok(*s, sa, sb, st, w));
}

TEST(LinkConditions, JunctionCurveOfThreeEdgesCannotShrink) {
  // Material 2 and 3 are two tetrahedra of one cube sharing the face
  // p q r = (2,2,2) (4,2,2) (4,4,4), inside material 1: the 1|2|3 curve is
  // the triangle p q r. Collapsing p -> q would make its edges pr and qr one.
  auto s = freudenthal(4, [](int i, int j, int k, int p) { return i == 1 && j == 1 && k == 1 && p < 2 ? 2 + p : 1; });
  const std::int32_t p = vid(*s, {2, 2, 2}), q = vid(*s, {4, 2, 2});
  const Star sp = star_of(*s, p), sq = star_of(*s, q);
  const Stratum st = classify(*s, sp);
  ASSERT_EQ(st.kind, kJunction);
  ASSERT_EQ(st.mats, (std::vector<std::int32_t>{1, 2, 3}));
  ASSERT_TRUE(stratum_allows(*s, sp, q, st, false));
  ASSERT_TRUE(tet_link(*s, p, q));
  LinkScratch w;
  EXPECT_FALSE(junction_curve_ok(*s, sp, sq, st));
  EXPECT_FALSE(boundary_links_ok(*s, sp, sq, st, w));
}

// ===========================================================================
// embedding: no_fold, OuterBoundary

namespace {
// Tetrahedra (O, O', P_k, P_k+1) around the vertical edge O O' = (8,8,0) -
// (8,8,4), with P_0..P_7 in the plane z = 0 at the angles 0°, 26.6°, 45°, 90°,
// 135°, 180°, 225°, 270° around O: a fan turning by 270°, open between P_7
// and P_0. Ids: O 0, O' 1, P_k 2 + k.
std::unique_ptr<State> fan270() {
  std::vector<L3> pts{{8, 8, 0}, {8, 8, 4}, {12, 8, 0}, {12, 10, 0}, {12, 12, 0}, {8, 12, 0}, {4, 12, 0}, {4, 8, 0}, {4, 4, 0}, {8, 4, 0}};
  std::vector<Cell> tets;
  for (int k = 0; k < 7; ++k) tets.push_back(orient_cell(pts, {0, 1, 2 + k, 3 + k}));
  return make_state(pts, tets, std::vector<std::int32_t>(tets.size(), 1));
}
}  // namespace

TEST(Embedding, NoFoldRejectsACollapseThatWrapsTheBoundaryAroundAnEdge) {
  // P7 -> P1: the moved tetrahedron (O, O', P6, P1) is positively oriented
  // (the quality rule's orientation test passes), but the fan around O O'
  // then turns by 386.6° and overlaps itself.
  auto s = fan270();
  const std::int32_t p1 = 3, p6 = 8, p7 = 9;
  ASSERT_GT(det3(s->pts[0], s->pts[1], s->pts[static_cast<std::size_t>(p6)], s->pts[static_cast<std::size_t>(p1)]) *
                det3(s->pts[0], s->pts[1], s->pts[static_cast<std::size_t>(p6)], s->pts[static_cast<std::size_t>(p7)]),
            0);
  Star a;
  FaceScratch fs;
  a.build(*s, p7, fs);
  EXPECT_FALSE(no_fold(*s, p7, p1, a));
}

TEST(Embedding, NoFoldRejectsABoundaryEdgeTurningByMoreThan2Pi) {
  // P7 -> B, B = (12,9,0) a point (of no tetrahedron) at 14° past P0: the
  // boundary edge O O' then turns by 225° + 149° = 374° > 2π.
  auto s = fan270();
  s->pts.push_back({12, 9, 0});  // u-space (6, 4.5, 0)
  s->inc.init(s->pts.size());
  for (std::size_t t = 0; t < s->tets.size(); ++t)
    for (auto v : s->tets[t]) s->inc.add(static_cast<std::size_t>(v), static_cast<std::int32_t>(t));
  const std::int32_t p6 = 8, p7 = 9, b = 10;
  ASSERT_GT(det3(s->pts[0], s->pts[1], s->pts[static_cast<std::size_t>(p6)], s->pts[static_cast<std::size_t>(b)]) *
                det3(s->pts[0], s->pts[1], s->pts[static_cast<std::size_t>(p6)], s->pts[static_cast<std::size_t>(p7)]),
            0);
  Star a;
  FaceScratch fs;
  a.build(*s, p7, fs);
  EXPECT_FALSE(no_fold(*s, p7, b, a));
  // Control: onto P0 = (12,8,0) instead, exactly 2π: the fan closes without overlap.
  EXPECT_TRUE(no_fold(*s, p7, 2, a));
}

TEST(Embedding, NoFoldAcceptsCollapsesThatKeepTheBoundaryFlat) {
  {
    // P1 -> P0 inside the fan's plane: it then turns by 270° still.
    auto s = fan270();
    Star a;
    FaceScratch fs;
    a.build(*s, 3, fs);
    EXPECT_TRUE(no_fold(*s, 3, 2, a));
  }
  {
    // A vertex of the flat bottom face of a 2^3 Freudenthal block moves to a
    // neighbour on that face.
    auto s = freudenthal(2, [](int, int, int, int) { return 1; });
    const std::int32_t a = vid(*s, {2, 2, 0}), b = vid(*s, {0, 2, 0});
    Star sa;
    FaceScratch fs;
    sa.build(*s, a, fs);
    std::int32_t hint = -1;
    ASSERT_TRUE(moved_tets_ok(*s, sa, b, QualityRule(1), hint));
    EXPECT_TRUE(no_fold(*s, a, b, sa));
  }
}

TEST(Embedding, SectorsAroundASkewEdgeAgreeWithAngles) {
  // Directions around the edge p -> p + e, e = (1, 1, 0), spanned by the
  // integer perpendicular basis f1 = (1, -1, 0), f2 = (0, 0, 1), each point
  // also shifted along e (which must not matter). Every sector [x, y) of
  // angle in (0, π) against every direction r, compared with atan2 angles
  // (distinct small lattice directions differ by far more than rounding).
  const L3 p{5, 7, 3}, q{6, 8, 3};
  std::vector<L3> pts;
  std::vector<double> angle;
  int shift = 0;
  for (int j = -2; j <= 2; ++j)
    for (int i = -2; i <= 2; ++i) {
      if (!i && !j) continue;
      const int t = (shift++ % 5) - 2;
      pts.push_back({p[0] + i + t, p[1] - i + t, p[2] + j});
      angle.push_back(std::atan2(-double(j), i * std::sqrt(2.0)));  // f1 x f2 = -e: clockwise about e
    }
  auto gcd_dir = [&](std::size_t k) {  // the primitive direction, for exact "same direction"
    int i = pts[k][0] - p[0] - (pts[k][0] - p[0] + pts[k][1] - p[1]) / 2, j = pts[k][2] - p[2];
    const int g = std::gcd(std::abs(i), std::abs(j));
    return std::pair{i / g, j / g};
  };
  const double two_pi = 2 * std::numbers::pi;
  auto ccw = [&](std::size_t from, std::size_t to) {  // angle from -> to, in [0, 2π)
    if (gcd_dir(from) == gcd_dir(to)) return 0.0;
    double d = std::fmod(angle[to] - angle[from] + 2 * two_pi, two_pi);
    return d;
  };
  int sectors = 0, inside = 0, same = 0;
  for (std::size_t x = 0; x < pts.size(); ++x)
    for (std::size_t y = 0; y < pts.size(); ++y) {
      const double w = ccw(x, y);
      const bool expect_same = gcd_dir(x) == gcd_dir(y);
      EXPECT_EQ(same_direction_around(p, q, pts[x], pts[y]), expect_same) << x << " " << y;
      same += expect_same;
      if (w == 0 || std::abs(w - std::numbers::pi) < 1e-9 || w > std::numbers::pi) continue;
      ++sectors;
      for (std::size_t r = 0; r < pts.size(); ++r) {
        const bool expect = ccw(x, r) < w && (gcd_dir(r) != gcd_dir(y));
        EXPECT_EQ(in_sector_around(p, q, pts[x], pts[y], pts[r]), expect) << x << " " << y << " " << r;
        inside += expect;
      }
    }
  EXPECT_GT(sectors, 100);
  EXPECT_GT(inside, 1000);
  EXPECT_GT(same, static_cast<int>(pts.size()));
}

namespace {
// The rule as first written: the angles around every edge of the moved
// tetrahedra summed in floating point, 2π for an interior edge, less than 2π
// for a boundary edge.
bool no_fold_by_angle_sums(const State& s, std::int32_t a, std::int32_t b, const Star& sa) {
  std::set<std::pair<std::int32_t, std::int32_t>> edges;
  for (auto t : sa.tets) {
    if (s.has(t, b)) continue;
    auto c = s.tets[static_cast<std::size_t>(t)];
    for (auto& v : c)
      if (v == a) v = b;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) edges.insert({std::min(c[i], c[j]), std::max(c[i], c[j])});
  }
  for (const auto& [p, q] : edges) {
    double sum = 0;
    int n = 0;
    std::set<std::int32_t> ov;
    std::set<std::int32_t> near;  // every tetrahedron holding p or q after the collapse holds p, q or a now
    for (auto v : {p, q, a})
      for (const std::int32_t* it = s.inc.begin(static_cast<std::size_t>(v)); it != s.inc.end(static_cast<std::size_t>(v)); ++it) near.insert(*it);
    for (const auto t0 : near) {
      const auto t = static_cast<std::size_t>(t0);
      if (!s.alive[t]) continue;
      auto c = s.tets[t];
      if (std::count(c.begin(), c.end(), a) && std::count(c.begin(), c.end(), b)) continue;
      for (auto& v : c)
        if (v == a) v = b;
      if (!std::count(c.begin(), c.end(), p) || !std::count(c.begin(), c.end(), q)) continue;
      std::vector<std::int32_t> o;
      for (auto v : c)
        if (v != p && v != q) o.push_back(v);
      const auto P = s.u(p), Q = s.u(q);
      std::array<double, 3> e{}, w0{}, w1{};
      for (int k = 0; k < 3; ++k) e[k] = Q[k] - P[k];
      auto perp = [&](std::int32_t v, std::array<double, 3>& x) {
        double f = 0, ee = 0;
        for (int k = 0; k < 3; ++k) x[k] = s.u(v)[k] - P[k], f += x[k] * e[k], ee += e[k] * e[k];
        for (int k = 0; k < 3; ++k) x[k] -= f / ee * e[k];
      };
      perp(o[0], w0), perp(o[1], w1);
      const double cx = w0[1] * w1[2] - w0[2] * w1[1], cy = w0[2] * w1[0] - w0[0] * w1[2], cz = w0[0] * w1[1] - w0[1] * w1[0];
      sum += std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), w0[0] * w1[0] + w0[1] * w1[1] + w0[2] * w1[2]);
      ov.insert(o[0]), ov.insert(o[1]);
      ++n;
    }
    const bool interior = static_cast<int>(ov.size()) == n;
    if (interior ? std::abs(sum - 2 * std::numbers::pi) > 1e-6 : sum > 2 * std::numbers::pi - 1e-9) return false;
  }
  return true;
}
}  // namespace

TEST(Embedding, NoFoldAgreesWithAngleSumsOnEveryCollapseOfDecimatedMeshes) {
  // Every collapse a -> b along an edge of a decimated mesh (most of its edges
  // were refused by some rule) whose moved tetrahedra are positively oriented:
  // the exact rule, which also skips the edges it proves unchanged, decides as
  // the floating-point sums over every edge.
  const std::vector<Image3> images = {
      image_of(14, [](int x, int y, int z) {  // a ball with a notch: folds possible at the notch's rim
        const int dx = x - 7, dy = y - 7, dz = z - 7;
        if (dx * dx + dy * dy + dz * dz > 30) return Label(0);
        return Label(x >= 8 && y >= 8 ? 0 : (z > 7 ? 2 : 1));
      }),
      image_of(10, [](int x, int y, int z) {  // two boxes touching along an edge (a pinch of the outer boundary)
        const bool b1 = x >= 2 && x < 5 && y >= 2 && y < 5 && z >= 2 && z < 8;
        const bool b2 = x >= 5 && x < 8 && y >= 5 && y < 8 && z >= 2 && z < 8;
        return Label(b1 ? 1 : (b2 ? 2 : 0));
      })};
  int tried = 0, refused = 0;
  for (const auto& im : images)
    for (const bool decimated : {false, true}) {
    auto f = fill_image(im, 1.0, decimated);
    const State& s = *f->s;
    FaceScratch fs;
    for (std::int32_t a = 0; a < static_cast<std::int32_t>(s.pts.size()); ++a) {
      Star sa;
      sa.build(s, a, fs);
      std::set<std::int32_t> nb;
      for (auto t : sa.tets)
        for (auto v : s.tets[static_cast<std::size_t>(t)])
          if (v != a) nb.insert(v);
      for (auto b : nb) {
        std::int32_t hint = -1;
        if (!moved_tets_ok(s, sa, b, QualityRule(0.01), hint)) continue;
        const bool expect = no_fold_by_angle_sums(s, a, b, sa);
        EXPECT_EQ(no_fold(s, a, b, sa), expect) << a << " -> " << b;
        ++tried, refused += !expect;
      }
    }
    }
  EXPECT_GT(tried, 1000);
  EXPECT_GT(refused, 0);
}

TEST(Embedding, NoFoldAgreesWithAngleSumsOnRandomFans) {
  // Fans of tetrahedra (O, O', P_k, P_k+1) around the edge O O' = (20,20,0) -
  // (20,20,6), the P_k at growing random angles (open fans up to 350°, or
  // closed), at random radii and heights, plus loose points as targets: every
  // collapse between them with positively oriented moved tetrahedra.
  std::mt19937 rng(7);
  int tried = 0, refused = 0, accepted = 0;
  for (int round = 0; round < 1500; ++round) {
    const bool closed = round % 3 == 0;
    const int k = 4 + static_cast<int>(rng() % 6);
    const double span = closed ? 2 * std::numbers::pi : (1.0 + 5.1 * static_cast<double>(rng() % 1000) / 1000.0);
    std::vector<double> cuts;
    for (int i = 0; i < k; ++i) cuts.push_back(span * static_cast<double>(rng() % 1000) / 1000.0);
    std::sort(cuts.begin(), cuts.end());
    std::vector<L3> pts{{20, 20, 0}, {20, 20, 6}};
    for (int i = 0; i < k; ++i) {
      const double r = static_cast<double>(6 + rng() % 10);
      pts.push_back({static_cast<std::int32_t>(std::lround(20 + r * std::cos(cuts[static_cast<std::size_t>(i)]))),
                     static_cast<std::int32_t>(std::lround(20 + r * std::sin(cuts[static_cast<std::size_t>(i)]))),
                     static_cast<std::int32_t>(rng() % 7) - 1});
    }
    for (int i = 0; i < 3; ++i)
      pts.push_back({static_cast<std::int32_t>(4 + rng() % 33), static_cast<std::int32_t>(4 + rng() % 33), static_cast<std::int32_t>(rng() % 7) - 1});
    std::vector<Cell> tets;
    bool ok = true;
    const int m = closed ? k : k - 1;
    for (int i = 0; i < m; ++i) {
      const Cell c{0, 1, 2 + i, 2 + (i + 1) % k};
      const auto d = det3(pts[0], pts[1], pts[static_cast<std::size_t>(c[2])], pts[static_cast<std::size_t>(c[3])]);
      if (d == 0 || (d < 0) != (det3(pts[0], pts[1], pts[2], pts[3]) < 0)) ok = false;  // rounding broke the fan
      if (ok) tets.push_back(orient_cell(pts, c));
    }
    if (!ok) continue;
    auto s = make_state(pts, tets, std::vector<std::int32_t>(tets.size(), 1));
    FaceScratch fs;
    for (std::int32_t a = 2; a < 2 + k; ++a) {
      Star sa;
      sa.build(*s, a, fs);
      for (std::int32_t b = 0; b < static_cast<std::int32_t>(pts.size()); ++b) {
        if (b == a) continue;
        std::int32_t hint = -1;
        if (!moved_tets_ok(*s, sa, b, QualityRule(0.01), hint)) continue;
        const bool expect = no_fold_by_angle_sums(*s, a, b, sa);
        EXPECT_EQ(no_fold(*s, a, b, sa), expect) << "round " << round << ": " << a << " -> " << b;
        ++tried, refused += !expect, accepted += expect;
      }
    }
  }
  EXPECT_GT(tried, 1000);
  EXPECT_GT(refused, 100);
  EXPECT_GT(accepted, 100);
}

namespace {
// Two separate tetrahedra, T1 near the origin and T2 = (8,8,8) (12,8,8)
// (8,12,8) (8,8,12), and loose vertices (no tetrahedra) for new triangles;
// the root is 16 half voxels wide (root level 3).
const std::vector<L3> kClashPts{
    {0, 0, 0}, {4, 0, 0}, {0, 4, 0}, {0, 0, 4},       // 0-3: T1
    {8, 8, 8}, {12, 8, 8}, {8, 12, 8}, {8, 8, 12},    // 4-7: T2
    {9, 9, 6}, {10, 9, 14}, {9, 10, 14},              // 8-10: a thin vertical triangle through T2
    {0, 12, 12}, {2, 12, 12}, {0, 14, 12},            // 11-13: far from both
    {10, 4, 8},                                       // 14: below T2's edge (8,8,8)-(12,8,8), in its plane
    {14, 14, 14}, {14, 12, 16},                       // 15-16: beyond T2's slanted face
    {9, 9, 5}, {9, 9, 11}};                           // 17-18: with (8,8,8), through T2's bottom face
std::unique_ptr<State> clash_state(bool with_t2) {
  std::vector<Cell> tets{orient_cell(kClashPts, {0, 1, 2, 3})};
  if (with_t2) tets.push_back(orient_cell(kClashPts, {4, 5, 6, 7}));
  return make_state(kClashPts, tets, std::vector<std::int32_t>(tets.size(), 1));
}
// The scene with its outer-boundary index (root level 3, cells of 8 half voxels).
struct ClashScene {
  std::unique_ptr<State> s;
  OuterBoundary ob;
  Region all;  // everything
  explicit ClashScene(bool with_t2) : s(clash_state(with_t2)) { ob.build(*s, 3, 8); }
};
// T2's four faces.
std::array<TriKey, 4> t2_faces() { return {tri_key(4, 5, 6), tri_key(4, 5, 7), tri_key(4, 6, 7), tri_key(5, 6, 7)}; }
}  // namespace

TEST(Embedding, OuterBoundaryClashFindsATriangleCrossingAnotherPartOfTheBoundary) {
  ClashScene scene(true);
  auto& [s, ob, all] = scene;
  // Through T2's bottom and slanted faces.
  EXPECT_EQ(ob.clash(*s, tri_key(8, 9, 10), -1, all), Tri::yes);
  // Far from both tetrahedra.
  EXPECT_EQ(ob.clash(*s, tri_key(11, 12, 13), -1, all), Tri::no);
  // Sharing T2's vertex (8,8,8) and leaving through its slanted face beyond it.
  EXPECT_EQ(ob.clash(*s, tri_key(4, 15, 16), -1, all), Tri::yes);
  // In the plane of T2's bottom face, outside it, along its edge (8,8,8)-(12,8,8):
  // it meets the boundary only along that edge and at its vertices.
  EXPECT_EQ(ob.clash(*s, tri_key(4, 5, 14), -1, all), Tri::no);
  // The faces holding `dying` do not count: every face the thin triangle
  // crosses holds (12,8,8).
  EXPECT_EQ(ob.clash(*s, tri_key(8, 9, 10), 5, all), Tri::no);
  EXPECT_EQ(ob.clash(*s, tri_key(8, 9, 10), 4, all), Tri::yes);  // (8,8,8) is not on the slanted face
  // Sharing the vertex (8,8,8) with T2's bottom face and crossing that face
  // beyond it (along (8,8,8)-(9,9,8)); the other faces it crosses hold (8,8,12).
  EXPECT_EQ(ob.clash(*s, tri_key(4, 17, 18), 7, all), Tri::yes);
  EXPECT_EQ(ob.clash(*s, tri_key(4, 17, 18), -1, all), Tri::yes);

  EXPECT_EQ(ob.is_outer(*s, tri_key(4, 5, 6), all), Tri::yes);
  EXPECT_EQ(ob.is_outer(*s, tri_key(0, 1, 2), all), Tri::yes);
  EXPECT_EQ(ob.is_outer(*s, tri_key(0, 1, 4), all), Tri::no);  // not a face
}

TEST(Embedding, OuterBoundaryInsertAddsFacesAndDeadFacesStopCounting) {
  // Built without T2; T2 is added to the mesh afterwards.
  ClashScene scene(false);
  auto& [s, ob, all] = scene;
  const Cell t2 = orient_cell(kClashPts, {4, 5, 6, 7});
  s->tets.push_back(t2);
  s->lab.push_back(1);
  s->alive.push_back(1);
  for (auto v : t2) s->inc.add(static_cast<std::size_t>(v), 1);
  EXPECT_EQ(ob.clash(*s, tri_key(8, 9, 10), -1, all), Tri::no);  // not indexed yet
  std::vector<std::size_t> cells;
  for (const auto& t : t2_faces()) ob.insert(*s, t, &cells);
  EXPECT_FALSE(cells.empty());
  EXPECT_EQ(ob.clash(*s, tri_key(8, 9, 10), -1, all), Tri::yes);
  // A triangle inside one cell (of 8 half voxels) is added to that cell
  // only; one spanning two cells along z (z 6..14) to both.
  {
    std::vector<std::size_t> one, two;
    ob.insert(*s, tri_key(0, 1, 2), &one);
    EXPECT_EQ(one.size(), 1u);
    ob.insert(*s, tri_key(8, 9, 10), &two);
    ASSERT_EQ(two.size(), 2u);
    EXPECT_NE(two[0], two[1]);
  }
  // T2 dies behind the index's back: its listed faces are skipped.
  s->alive[1] = 0;
  EXPECT_EQ(ob.clash(*s, tri_key(8, 9, 10), -1, all), Tri::no);
}

TEST(Embedding, OuterBoundaryEraseDropsAFaceThatLeftTheBoundary) {
  // T2 alive and indexed: the thin triangle clashes with it.
  ClashScene scene(true);
  auto& [s, ob, all] = scene;
  ASSERT_EQ(ob.clash(*s, tri_key(8, 9, 10), -1, all), Tri::yes);
  const std::size_t bytes = ob.bytes();
  // Erasing T2's faces (as a collapse does when they leave the outer
  // boundary) removes every record: no clash although T2 is still alive.
  for (const auto& t : t2_faces()) ob.erase(*s, t);
  EXPECT_EQ(ob.clash(*s, tri_key(8, 9, 10), -1, all), Tri::no);
  // Erasing a face that is not listed changes nothing; T1's faces stay.
  ob.erase(*s, tri_key(11, 12, 13));
  EXPECT_EQ(ob.clash(*s, tri_key(4, 15, 16), -1, all), Tri::no);  // it only met T2
  // Inserted again, one face of T2 is found again (records are reused in place).
  ob.insert(*s, tri_key(4, 5, 6));
  ob.insert(*s, tri_key(4, 6, 7));
  EXPECT_EQ(ob.clash(*s, tri_key(8, 9, 10), -1, all), Tri::yes);
  EXPECT_EQ(ob.bytes(), bytes);
}

namespace {
// The outer faces of the alive tetrahedra (one tetrahedron each), sorted.
std::vector<TriKey> true_outer_faces(const State& s) {
  std::vector<TriKey> out;
  for (const auto& [k, l] : face_labels(s))
    if (l.size() == 2 && l[1] == kOutside) out.push_back(tri_key(k[0], k[1], k[2]));
  std::sort(out.begin(), out.end());
  return out;
}

// The collapse a -> b as decimate.cpp commits it (the index is updated first).
void commit_collapse(State& s, OuterBoundary& ob, const Star& sa, std::int32_t b) {
  const Region all;
  ob.update_for_collapse(s, sa, b, all);
  apply_collapse(s, sa, b);
}
}  // namespace

TEST(Embedding, OuterBoundaryIndexStaysExactThroughCollapses) {
  // Collapses of boundary vertices that pass the link condition, on a block
  // of Kuhn cubes with tetrahedra left out (a ragged outer boundary with
  // tunnels and overhangs): after each, the index lists exactly the outer
  // faces. Among them are collapses where an inner face (a, x, y) of a dying
  // tetrahedron abxy leaves its outer face (b, x, y) on the boundary (held by
  // the tetrahedron that was axyw), and ones where (b, x, y) flips.
  for (int seed = 0; seed < 4; ++seed) {
    auto s = freudenthal(4, [&](int i, int j, int k, int p) {
      const int h = (i * 7 + j * 13 + k * 29 + p * 5 + seed * 11) % 9;
      return h == 0 ? -1 : 1;
    });
    OuterBoundary ob;
    ob.build(*s, 2, 8);
    ASSERT_EQ(ob.records(), true_outer_faces(*s)) << "seed " << seed;
    std::vector<char> dead(s->pts.size(), 0);
    LinkScratch ls;
    int collapses = 0, flips = 0, kept = 0;
    for (std::int32_t a = 0; a < static_cast<std::int32_t>(s->pts.size()); ++a) {
      const Star sa = star_of(*s, a);
      if (sa.tets.empty()) continue;
      const bool outer = std::any_of(sa.faces.begin(), sa.faces.end(), [](const Face& f) { return f.l1 == kOutside; });
      if (!outer) continue;
      std::vector<std::int32_t> nb;
      for (const auto& f : sa.faces) nb.push_back(f.x), nb.push_back(f.y);
      sort_unique(nb);
      for (auto b : nb) {
        if (dead[static_cast<std::size_t>(b)]) continue;
        const Star sb = star_of(*s, b);
        if (!tet_link_ok(*s, sa, sb, ls)) continue;
        for (const auto& f : sa.faces)
          if (f.l1 != kOutside)
            for (auto t : sa.tets)
              if (s->has(t, b) && s->has(t, f.x) && s->has(t, f.y) && f.x != b && f.y != b) ++kept;
        for (const auto& f : sa.faces)
          if (f.l1 == kOutside && f.x != b && f.y != b && s->has(f.t0, b)) ++flips;
        commit_collapse(*s, ob, sa, b);
        dead[static_cast<std::size_t>(a)] = 1;
        ++collapses;
        ASSERT_EQ(ob.records(), true_outer_faces(*s)) << "seed " << seed << ", collapse " << a << " -> " << b;
        break;
      }
    }
    EXPECT_GT(collapses, 20) << "seed " << seed;
    EXPECT_GT(kept, 0) << "seed " << seed;
    EXPECT_GT(flips, 0) << "seed " << seed;
  }
}

TEST(Decimation, LabelledFacesListsEachFaceBetweenLabelsOnceInKeyOrder) {
  auto s = clash_state(true);
  s->lab[1] = 2;  // T2 another material
  const auto faces = labelled_faces(*s);
  // Two disjoint tetrahedra: their eight faces, all on the outer boundary.
  ASSERT_EQ(faces.size(), 8u);
  for (std::size_t i = 0; i < faces.size(); ++i) {
    EXPECT_EQ(faces[i].l1, kOutside);
    if (i) {
      EXPECT_TRUE(faces[i - 1].t < faces[i].t);
    }
  }
  EXPECT_EQ(std::count_if(faces.begin(), faces.end(), [](const LabelledFace& f) { return f.l0 == 2; }), 4);
}

// ===========================================================================
// fidelity_witnesses: FidelityWitnesses::mesh_to_image_ok, image_to_mesh, commit

namespace {
P3 U(const State& s, std::int32_t v) {
  const auto u = s.u(v);
  return {u[0], u[1], u[2]};
}

// Every face of the mesh with different labels on its sides.
std::vector<MovedTriangle> interface_triangles(const State& s) {
  std::vector<MovedTriangle> out;
  for (const auto& [k, l] : face_labels(s))
    if (l[0] != l[1]) out.push_back({tri_key(k[0], k[1], k[2]), {l[0], l[1]}});
  return out;
}

// The boundary triangles that move in a -> b, as the driver lists them.
std::vector<MovedTriangle> moved_of(const Star& a, std::int32_t b) {
  std::vector<MovedTriangle> m;
  for (const auto& f : a.faces)
    if (f.l0 != f.l1 && f.x != b && f.y != b) m.push_back({tri_key(b, f.x, f.y), {f.l0, f.l1}});
  return m;
}

// Distance from the box [lo, hi]^3 (u-space) surface, for a point inside it.
double depth_in_box(const P3& p, double lo, double hi) {
  double d = 1e300;
  for (int a = 0; a < 3; ++a) d = std::min({d, p[static_cast<std::size_t>(a)] - lo, hi - p[static_cast<std::size_t>(a)]});
  return d;
}
// The vertex deepest inside the box [4, 12]^3 (the first of the deepest).
std::int32_t deepest_in_box(const State& s) {
  std::int32_t deep = 0;
  for (std::int32_t v = 0; v < static_cast<std::int32_t>(s.pts.size()); ++v)
    if (depth_in_box(U(s, v), 4, 12) > depth_in_box(U(s, deep), 4, 12)) deep = v;
  return deep;
}
// Is u on the box's face u_z = 4?
bool on_bottom_face(const P3& u) { return u[2] == 4 && u[0] >= 4 && u[0] <= 12 && u[1] >= 4 && u[1] <= 12; }

struct BoxCase {
  std::unique_ptr<Filled> f;
  FidelityWitnesses fw;
};
// Material 1 in the voxels [4,12)^3 of a 16^3 image (u-space box [4,12]^3), filled with h = 1.
std::unique_ptr<BoxCase> box_case() {
  auto c = std::make_unique<BoxCase>();
  c->f = fill_image(box_image(16, 4, 12), 1.0);
  c->fw.setup(*c->f->s, c->f->rf.reference, 1.0, 1.0, 0);
  return c;
}
}  // namespace

namespace {
// Every vertex lists exactly the entries with a witness through it, each once
// (the vertex `gone` has been collapsed away: not checked).
void expect_vertex_lists_exact(const FidelityWitnesses& fw, const State& s, std::int32_t gone) {
  std::vector<std::vector<std::int32_t>> expected(s.pts.size());
  for (std::int32_t id = 0; id < static_cast<std::int32_t>(fw.entries()); ++id) {
    const WitnessEntry& e = fw.entry(id);
    std::vector<std::int32_t> vs;
    for (int k = 0; k < e.n; ++k)
      for (auto v : {e.w[static_cast<std::size_t>(k)].a, e.w[static_cast<std::size_t>(k)].b, e.w[static_cast<std::size_t>(k)].c}) vs.push_back(v);
    std::sort(vs.begin(), vs.end());
    vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
    for (auto v : vs) expected[static_cast<std::size_t>(v)].push_back(id);
  }
  std::size_t listed = 0;
  for (std::int32_t v = 0; v < static_cast<std::int32_t>(s.pts.size()); ++v) {
    if (v == gone) continue;
    auto got = fw.entries_through(v);
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, expected[static_cast<std::size_t>(v)]) << "vertex " << v;
    listed += got.size();
  }
  EXPECT_GT(listed, 0u);
}
}  // namespace

TEST(FidelityWitnesses, MeshToImageAcceptsTrianglesOnTheVoxelFaces) {
  auto c = box_case();
  const State& s = *c->f->s;
  // Every interface triangle of the filled mesh is within h(M,I) (refinement's guarantee).
  const auto all = interface_triangles(s);
  ASSERT_FALSE(all.empty());
  EXPECT_TRUE(c->fw.mesh_to_image_ok(s, all));
  // A large triangle of three mesh vertices lying in the box's face u_z = 4:
  // the triangle lies in that face, at distance 0 from material 1's voxel faces.
  std::int32_t lo = -1, right = -1, up = -1;
  for (std::int32_t v = 0; v < static_cast<std::int32_t>(s.pts.size()); ++v) {
    const P3 u = U(s, v);
    if (!on_bottom_face(u)) continue;
    if (lo < 0 || u[0] + u[1] < U(s, lo)[0] + U(s, lo)[1]) lo = v;
    if (right < 0 || u[0] - u[1] > U(s, right)[0] - U(s, right)[1]) right = v;
    if (up < 0 || u[1] - u[0] > U(s, up)[1] - U(s, up)[0]) up = v;
  }
  ASSERT_TRUE(lo >= 0 && lo != right && lo != up && right != up);
  EXPECT_TRUE(c->fw.mesh_to_image_ok(s, {{tri_key(lo, right, up), {1, kOutside}}}));
}

TEST(FidelityWitnesses, MeshToImageRejectsATriangleFartherThanTheBound) {
  auto c = box_case();
  const State& s = *c->f->s;
  // The deepest vertex (4 voxels inside the box: more than h(M,I) = 1 from
  // every voxel face of material 1, which are the box's faces) and two
  // vertices of the face u_z = 4.
  const std::int32_t deep = deepest_in_box(s);
  ASSERT_GT(depth_in_box(U(s, deep), 4, 12), 2.0);
  std::vector<std::int32_t> face;
  for (std::int32_t v = 0; v < static_cast<std::int32_t>(s.pts.size()) && face.size() < 2; ++v) {
    const P3 u = U(s, v);
    if (on_bottom_face(u)) face.push_back(v);
  }
  ASSERT_EQ(face.size(), 2u);
  const TriKey t = tri_key(deep, face[0], face[1]);
  EXPECT_FALSE(c->fw.mesh_to_image_ok(s, {{t, {1, kOutside}}}));
  EXPECT_FALSE(c->fw.mesh_to_image_ok(s, {{tri_key(face[0], face[1], deep), {kOutside, 1}}}));
  // Only materials count: the background and the outside have no bound.
  EXPECT_TRUE(c->fw.mesh_to_image_ok(s, {{t, {0, kOutside}}}));
  // A material with no voxel faces at all is farther than any bound.
  EXPECT_FALSE(c->fw.mesh_to_image_ok(s, {{tri_key(face[0], face[1], deep), {7, kOutside}}}));
}

TEST(FidelityWitnesses, ImageToMeshRejectsUncoveringAVoxelFace) {
  // A boundary vertex a near a corner of the box moves to the deepest
  // vertex. Afterwards some corner point of the box (a point of material 1's
  // voxel faces) is farther than h(I,M) = 1 from every boundary triangle of
  // material 1 (computed here by brute force): the rule must refuse.
  auto c = box_case();
  const State& s = *c->f->s;
  const std::int32_t deep = deepest_in_box(s);
  const auto tris = interface_triangles(s);
  std::vector<std::int32_t> boundary;
  for (const auto& m : tris) boundary.insert(boundary.end(), {m.t.a, m.t.b, m.t.c});
  sort_unique(boundary);
  std::vector<P3> corners;
  for (int m = 0; m < 8; ++m) corners.push_back({m & 1 ? 12.0 : 4.0, m & 2 ? 12.0 : 4.0, m & 4 ? 12.0 : 4.0});
  int tried = 0;
  for (std::int32_t a : boundary) {
    if (c->fw.frozen(a)) continue;
    const Star sa = star_of(s, a), sb = star_of(s, deep);
    const auto moved = moved_of(sa, deep);
    // Material 1's boundary after the collapse: the untouched triangles and the moved ones.
    std::vector<TriKey> after;
    for (const auto& m : tris)
      if (m.t.a != a && m.t.b != a && m.t.c != a) after.push_back(m.t);
    for (const auto& m : moved) after.push_back(m.t);
    bool uncovered = false;
    for (const auto& p : corners) {
      double d = 1e300;
      for (const auto& t : after) d = std::min(d, dist_point_triangle(p, U(s, t.a), U(s, t.b), U(s, t.c)));
      uncovered |= d > 1.01;
    }
    if (!uncovered) continue;
    ++tried;
    std::vector<std::pair<std::int32_t, WitnessEntry>> updates;
    EXPECT_EQ(c->fw.image_to_mesh(s, a, sb, moved, Region{}, updates), Tri::no) << "vertex " << a;
  }
  EXPECT_GT(tried, 0);
}

TEST(FidelityWitnesses, ImageToMeshAcceptsAMoveInsideAFlatFaceAndCommitUpdatesTheWitnesses) {
  // a in the middle of the box's face u_z = 4, all its boundary triangles in
  // that plane, moves to a neighbour b in the plane that sees the whole fan
  // (every moved triangle keeps its orientation, same total area): material
  // 1's boundary is the same point set afterwards, so every voxel face stays
  // as close to it as before.
  auto c = box_case();
  const State& s = *c->f->s;
  std::int32_t a = -1, b = -1;
  for (std::int32_t v = 0; v < static_cast<std::int32_t>(s.pts.size()) && a < 0; ++v) {
    const P3 u = U(s, v);
    if (u[2] != 4 || u[0] < 6 || u[0] > 10 || u[1] < 6 || u[1] > 10 || c->fw.frozen(v)) continue;
    const Star sv = star_of(s, v);
    std::vector<const Face*> bf;
    bool flat = true;
    for (const auto& f : sv.faces)
      if (f.l0 != f.l1) bf.push_back(&f), flat &= U(s, f.x)[2] == 4 && U(s, f.y)[2] == 4;
    if (!flat || bf.size() < 3) continue;
    auto area2 = [&](const P3& p, const P3& q, const P3& r) { return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]); };
    for (const Face* f0 : bf)
      for (std::int32_t w : {f0->x, f0->y}) {
        double before = 0, after = 0;
        bool keeps = true;
        for (const Face* f : bf) {
          const double ar = area2(U(s, v), U(s, f->x), U(s, f->y));
          const double sg = ar > 0 ? 1 : -1;
          before += std::abs(ar);
          if (f->x == w || f->y == w) continue;  // vanishes
          const double br = sg * area2(U(s, w), U(s, f->x), U(s, f->y));
          keeps &= br > 0;
          after += br;
        }
        if (keeps && std::abs(before - after) < 1e-9 && a < 0) a = v, b = w;
      }
  }
  ASSERT_GE(a, 0) << "no flat face vertex with a neighbour seeing its fan";
  const Star sa = star_of(s, a), sb = star_of(s, b);
  const auto moved = moved_of(sa, b);
  std::vector<std::pair<std::int32_t, WitnessEntry>> updates;
  ASSERT_EQ(c->fw.image_to_mesh(s, a, sb, moved, Region{}, updates), Tri::yes);
  ASSERT_FALSE(updates.empty());  // a's triangles witnessed the faces under its fan
  for (const auto& [id, e] : updates) {
    EXPECT_EQ(e.material, 1);
    ASSERT_GT(e.n, 0);
    for (int k = 0; k < e.n; ++k) {
      const auto& w = e.w[static_cast<std::size_t>(k)];
      EXPECT_TRUE(w.a != a && w.b != a && w.c != a) << "a witness still holds the vertex that moves";
    }
  }
  // After commit no entry holds a any more: the same question has nothing to recertify.
  expect_vertex_lists_exact(c->fw, s, -1);
  c->fw.commit(updates, a);
  expect_vertex_lists_exact(c->fw, s, a);
  EXPECT_TRUE(c->fw.entries_through(a).empty());
  std::vector<std::pair<std::int32_t, WitnessEntry>> again;
  EXPECT_EQ(c->fw.image_to_mesh(s, a, sb, moved, Region{}, again), Tri::yes);
  EXPECT_TRUE(again.empty());
}

TEST(FidelityWitnesses, ImageToMeshAnswersTheSameWhicheverEntryIsTriedFirst) {
  // Every boundary vertex a of the box towards every neighbour b, in the
  // whole mesh and in small regions (so that some entries reach outside):
  // the answer and the updates must not depend on the hint `failed` (the
  // entry tried first), and a refusal leaves in it an entry that fails.
  auto c = box_case();
  const State& s = *c->f->s;
  const auto tris = interface_triangles(s);
  std::vector<std::int32_t> boundary;
  for (const auto& m : tris) boundary.insert(boundary.end(), {m.t.a, m.t.b, m.t.c});
  sort_unique(boundary);
  int no = 0, yes = 0, unknown = 0, hinted_refusals = 0;
  auto same = [](const auto& x, const auto& y) {
    if (x.size() != y.size()) return false;
    for (std::size_t k = 0; k < x.size(); ++k) {
      const auto &e = x[k].second, &f = y[k].second;
      if (x[k].first != y[k].first || e.n != f.n || e.face != f.face) return false;
      for (int j = 0; j < e.n; ++j)
        if (!(e.w[static_cast<std::size_t>(j)] == f.w[static_cast<std::size_t>(j)])) return false;
    }
    return true;
  };
  for (std::int32_t a : boundary) {
    if (c->fw.frozen(a)) continue;
    const Star sa = star_of(s, a);
    std::vector<std::int32_t> nbrs;
    for (const auto& f : sa.faces) nbrs.insert(nbrs.end(), {f.x, f.y});
    sort_unique(nbrs);
    const auto entries = c->fw.entries_through(a);
    for (std::int32_t b : nbrs) {
      const Star sb = star_of(s, b);
      const auto moved = moved_of(sa, b);
      for (int reach : {0, 3, 6}) {
        Region r;
        if (reach > 0) {
          r.everything = false;
          for (int x = 0; x < 3; ++x) r.lo[x] = s.pts[static_cast<std::size_t>(a)][x] - reach, r.hi[x] = s.pts[static_cast<std::size_t>(a)][x] + reach;
        }
        std::vector<std::pair<std::int32_t, WitnessEntry>> plain;
        const Tri want = c->fw.image_to_mesh(s, a, sb, moved, r, plain);
        (want == Tri::no ? no : want == Tri::yes ? yes : unknown)++;
        std::vector<std::int32_t> hints{-1};
        hints.insert(hints.end(), entries.begin(), entries.end());
        for (std::int32_t h : hints) {
          std::int32_t failed = h;
          std::vector<std::pair<std::int32_t, WitnessEntry>> got;
          ASSERT_EQ(c->fw.image_to_mesh(s, a, sb, moved, r, got, &failed), want) << a << " -> " << b << " hint " << h;
          if (want == Tri::no) {
            // The entry left in the hint fails on its own: tried first, it refuses at once.
            std::int32_t again = failed;
            std::vector<std::pair<std::int32_t, WitnessEntry>> none;
            ASSERT_GE(failed, 0);
            EXPECT_EQ(c->fw.image_to_mesh(s, a, sb, moved, r, none, &again), Tri::no);
            EXPECT_EQ(again, failed);
            hinted_refusals += h >= 0;
          } else {
            EXPECT_TRUE(same(got, plain)) << a << " -> " << b << " hint " << h;
            EXPECT_EQ(failed, h);
          }
        }
      }
    }
  }
  EXPECT_GT(no, 20);
  EXPECT_GT(yes, 20);
  EXPECT_GT(unknown, 5);
  EXPECT_GT(hinted_refusals, 20);
}

namespace {
// The faces of material l in a reference, by (axis, cell).
std::map<std::pair<int, std::array<std::int64_t, 3>>, std::int32_t> faces_by_cell(const detail::FidelityReference<3>& ref, Label l) {
  std::map<std::pair<int, std::array<std::int64_t, 3>>, std::int32_t> out;
  for (std::size_t i = 0; i < ref.faces.size(); ++i)
    if (ref.faces[i].below == l || ref.faces[i].above == l)
      out[{ref.faces[i].axis, {ref.faces[i].p[0], ref.faces[i].p[1], ref.faces[i].p[2]}}] = static_cast<std::int32_t>(i);
  return out;
}
}  // namespace

TEST(FidelityWitnesses, WitnessUnitsHoldEachFaceOnceAndBlockOnlyWholeBlocksTheBoundCanHold) {
  // Against a brute force over each material's faces: every face is in
  // exactly one unit; a face is in a block exactly when the aligned 2 x 2
  // block around it is all the material's faces and h(I,M) is at least twice
  // the longer side of the faces (anisotropic scales: only the faces whose
  // two sides are short enough).
  const std::vector<Image3> images = {box_image(16, 4, 12), blocky_random_image(3, 16, 2), blocky_random_image(4, 12, 1)};
  std::size_t blocks_seen = 0;
  for (std::size_t im = 0; im < images.size(); ++im) {
    const IsoGrid<3> iso = make_iso_grid(images[im]);
    const auto ref = detail::fidelity_reference(iso, 0, true);
    for (Label l = 1; l <= 3; ++l) {
      const auto by_cell = faces_by_cell(ref, l);
      if (by_cell.empty()) continue;
      std::vector<std::int32_t> ids;
      for (std::size_t i = 0; i < ref.faces.size(); ++i)
        if (ref.faces[i].below == l || ref.faces[i].above == l) ids.push_back(static_cast<std::int32_t>(i));
      detail::engine::FaceTargets<3> T;
      T.build(ref.faces, ids, ref.grid.dims, ref.scale, &ref.grid, l, 0);
      for (const Vec<3> scale : {Vec<3>{1, 1, 1}, Vec<3>{1, 1, 2}})
        for (double h : {1.0, 2.0, 3.9}) {
          const auto units = witness_units(ref.faces, ids, T, scale, h);
          std::map<std::int32_t, int> seen;
          for (const auto& u : units) {
            ASSERT_TRUE(u.span == 1 || u.span == 2);
            for (int k = 0; k < (u.span == 2 ? 4 : 1); ++k) {
              ASSERT_GE(u.faces[static_cast<std::size_t>(k)], 0);
              ++seen[u.faces[static_cast<std::size_t>(k)]];
            }
            if (u.span == 1) continue;
            ++blocks_seen;
            const auto& f0 = ref.faces[static_cast<std::size_t>(u.faces[0])];
            const int a = f0.axis, b = (a + 1) % 3, c = (a + 2) % 3;
            EXPECT_EQ(f0.p[b] % 2, 0);
            EXPECT_EQ(f0.p[c] % 2, 0);
            for (int k = 0; k < 4; ++k) {
              const auto& f = ref.faces[static_cast<std::size_t>(u.faces[static_cast<std::size_t>(k)])];
              EXPECT_EQ(f.axis, a);
              EXPECT_EQ(f.p[a], f0.p[a]);
              EXPECT_EQ(f.p[b], f0.p[b] + (k & 1));
              EXPECT_EQ(f.p[c], f0.p[c] + (k >> 1));
            }
          }
          ASSERT_EQ(seen.size(), ids.size());
          for (const auto& [id, n] : seen) EXPECT_EQ(n, 1) << "face " << id;
          // Which faces are in blocks, by brute force.
          std::map<std::int32_t, bool> in_block;
          for (const auto& u : units)
            for (int k = 0; k < (u.span == 2 ? 4 : 1); ++k) in_block[u.faces[static_cast<std::size_t>(k)]] = u.span == 2;
          for (const auto& [key, id] : by_cell) {
            const int a = key.first, b = (a + 1) % 3, c = (a + 2) % 3;
            auto q = key.second;
            q[static_cast<std::size_t>(b)] -= q[static_cast<std::size_t>(b)] % 2, q[static_cast<std::size_t>(c)] -= q[static_cast<std::size_t>(c)] % 2;
            bool whole = h >= 2 * std::max(scale[b], scale[c]);
            for (int k = 0; k < 4; ++k) {
              auto r = q;
              r[static_cast<std::size_t>(b)] += k & 1, r[static_cast<std::size_t>(c)] += k >> 1;
              whole &= by_cell.count({a, r}) > 0;
            }
            EXPECT_EQ(in_block[id], whole) << "image " << im << " label " << l << " h " << h << " face " << id;
          }
        }
    }
  }
  EXPECT_GT(blocks_seen, 100u);
}

TEST(FidelityWitnesses, EveryFaceLiesInAnEntryItsWitnessesCertifyOrItsTrianglesAreFrozen) {
  // At h(I,M) = 2 entries cover blocks of four faces. Every face of every
  // material lies in the rectangle of one entry of that material, whose
  // witnesses hold every point of the rectangle within the bound (sampled on
  // a grid of each face, brute force), or else every triangle of the
  // material near the face has its vertices frozen (setup's fallback).
  // (On the torus some whole blocks are not certified by one triangle of the
  // fill: their faces are certified one by one; none on 117 random images.)
  std::size_t blocks = 0;
  for (const Image3& im : {box_image(16, 4, 12), blocky_random_image(3, 16, 2), std::get<Image3>(make_phantom("torus", 28).value())}) {
    auto f = fill_image(im, 2.0);
    const State& s = *f->s;
    const auto& ref = f->rf.reference;
    FidelityWitnesses fw;
    fw.setup(s, ref, 2.0, 2.0, 0);
    const auto tris = interface_triangles(s);
    std::size_t covered = 0;
    std::vector<std::map<std::int32_t, std::int32_t>> entry_of(4);  // per material: face -> entry
    for (std::int32_t id = 0; id < static_cast<std::int32_t>(fw.entries()); ++id) {
      const WitnessEntry& e = fw.entry(id);
      blocks += e.span == 2;
      const auto rect = fw.entry_rect(e.face, e.span);
      const auto& f0 = ref.faces[static_cast<std::size_t>(e.face)];
      for (std::size_t i = 0; i < ref.faces.size(); ++i) {
        const auto& g = ref.faces[i];
        if ((g.below != e.material && g.above != e.material) || g.axis != f0.axis || g.p[g.axis] != f0.p[f0.axis]) continue;
        const auto r = ref.rect(g);
        bool inside = true;
        for (int x = 0; x < 3; ++x) inside &= r.lo[x] >= rect.lo[x] && r.hi[x] <= rect.hi[x];
        if (!inside) continue;
        EXPECT_EQ(entry_of[static_cast<std::size_t>(e.material)].count(static_cast<std::int32_t>(i)), 0u) << "face in two entries";
        entry_of[static_cast<std::size_t>(e.material)][static_cast<std::int32_t>(i)] = id;
        // Sampled points of the face within the bound of the entry's witnesses.
        for (int u = 0; u <= 4; ++u)
          for (int v = 0; v <= 4; ++v) {
            P3 p{};
            const int b = (g.axis + 1) % 3, c = (g.axis + 2) % 3;
            p[static_cast<std::size_t>(g.axis)] = r.c;
            p[static_cast<std::size_t>(b)] = r.lo[b] + (r.hi[b] - r.lo[b]) * u / 4;
            p[static_cast<std::size_t>(c)] = r.lo[c] + (r.hi[c] - r.lo[c]) * v / 4;
            double d = 1e300;
            for (int k = 0; k < e.n; ++k) {
              const auto& w = e.w[static_cast<std::size_t>(k)];
              d = std::min(d, dist_point_triangle(p, U(s, w.a), U(s, w.b), U(s, w.c)));
            }
            EXPECT_LE(d, 2.0 + 1e-9) << "entry " << id;
          }
      }
    }
    for (std::size_t i = 0; i < ref.faces.size(); ++i)
      for (Label l : {ref.faces[i].below, ref.faces[i].above}) {
        if (l == 0) continue;
        if (entry_of[l].count(static_cast<std::int32_t>(i))) {
          ++covered;
          continue;
        }
        const auto r = ref.rect(ref.faces[i]);
        P3 centre{};
        for (int x = 0; x < 3; ++x) centre[static_cast<std::size_t>(x)] = (r.lo[x] + r.hi[x]) / 2;
        for (const auto& m : tris) {
          if (m.labels[0] != l && m.labels[1] != l) continue;
          if (dist_point_triangle(centre, U(s, m.t.a), U(s, m.t.b), U(s, m.t.c)) > 2.0) continue;
          EXPECT_TRUE(fw.frozen(m.t.a) && fw.frozen(m.t.b) && fw.frozen(m.t.c)) << "face " << i << " of " << l << " uncovered";
        }
      }
    EXPECT_GT(covered, 0u);
  }
  EXPECT_GT(blocks, 10u);
}

// ===========================================================================
// single_manifold: single_manifold, LeafMemberships

namespace {
// An image with a uniform tree of 2^leaf_level-voxel leaves over a root of
// 2^root_level voxels at the image's corner.
struct Voxels {
  Image3 image;
  IsoGrid<3> iso;
  octree::RootedGrid<3> rooted;
  octree::LinearTree<3> tree;
};
std::unique_ptr<Voxels> voxels(Image3 image, int root_level, int leaf_level) {
  auto v = std::make_unique<Voxels>();
  v->image = std::move(image);
  v->iso = make_iso_grid(v->image);
  v->rooted.grid = &v->iso;
  v->rooted.origin = {0, 0, 0};
  v->rooted.background = 0;
  v->tree = octree::make_root<3>(root_level);
  for (int l = root_level; l > leaf_level; --l) v->tree = octree::split_leaves(v->tree, std::vector<char>(v->tree.size(), 1));
  return v;
}
// The leaves holding the voxels of the boxes [lo, hi).
std::vector<std::int32_t> leaves_in(const octree::LinearTree<3>& t, std::initializer_list<std::array<int, 6>> boxes) {
  std::vector<std::int32_t> out;
  for (const auto& b : boxes)
    for (int z = b[2]; z < b[5]; ++z)
      for (int y = b[1]; y < b[4]; ++y)
        for (int x = b[0]; x < b[3]; ++x) out.push_back(static_cast<std::int32_t>(t.find({x, y, z})));
  sort_unique(out);
  return out;
}
const std::vector<std::int32_t> kBoxMats{kOutside, 1};
}  // namespace

TEST(SingleManifold, TwoMaterialsOneDiskOrNot) {
  auto v = voxels(box_image(16, 4, 12), 4, 0);
  auto sm = [&](std::initializer_list<std::array<int, 6>> boxes) {
    return single_manifold(v->tree, v->rooted, leaves_in(v->tree, boxes), kBoxMats, 0);
  };
  // 2x2x2 voxels across the middle of the face z = 4: a 2x2 patch of it.
  EXPECT_TRUE(sm({{7, 7, 3, 9, 9, 5}}));
  // Across the box's edge x = 4, z = 4: two patches meeting along an edge, still one disk.
  EXPECT_TRUE(sm({{3, 7, 3, 5, 9, 5}}));
  // Two such patches on opposite faces: two disks.
  EXPECT_FALSE(sm({{7, 7, 3, 9, 9, 5}, {7, 7, 11, 9, 9, 13}}));
  // Two patches on the same face, diagonal to each other: two disks (the
  // face between them is not in the union).
  EXPECT_FALSE(sm({{5, 5, 3, 7, 7, 5}, {9, 9, 3, 11, 11, 5}}));
  // The whole box: a sphere.
  EXPECT_FALSE(sm({{3, 3, 3, 13, 13, 13}}));
  // Nowhere near the interface: no disk at all.
  EXPECT_FALSE(sm({{0, 0, 0, 2, 2, 2}}));
  // The stratum asked for is not there (material 2 does not exist).
  EXPECT_FALSE(single_manifold(v->tree, v->rooted, leaves_in(v->tree, {{7, 7, 3, 9, 9, 5}}), {1, 2}, 0));
}

TEST(SingleManifold, PinchedInterfaceIsNoDisk) {
  // Two cubes of material 1 sharing only the edge x = y = 8, z in [4,8].
  auto v = voxels(image_of(16, [](int x, int y, int z) -> Label {
                    const bool a = x >= 4 && x < 8 && y >= 4 && y < 8 && z >= 4 && z < 8;
                    const bool b = x >= 8 && x < 12 && y >= 8 && y < 12 && z >= 4 && z < 8;
                    return a || b ? 1 : 0;
                  }),
                  4, 0);
  EXPECT_FALSE(single_manifold(v->tree, v->rooted, leaves_in(v->tree, {{7, 7, 5, 9, 9, 7}}), kBoxMats, 0));
  // Control: across the middle of one cube's face, a disk.
  EXPECT_TRUE(single_manifold(v->tree, v->rooted, leaves_in(v->tree, {{5, 5, 3, 7, 7, 5}}), kBoxMats, 0));
}

TEST(SingleManifold, ThreeMaterialsOneArcOrNot) {
  // In the box [2,14)^3: 1 for x < 8, 2 for x >= 8 and y < 8, 3 for x >= 8 and
  // y >= 8: the 1|2|3 curve is the line x = y = 8, z in [2,14].
  auto v = voxels(image_of(16, [](int x, int y, int z) -> Label {
                    if (x < 2 || x >= 14 || y < 2 || y >= 14 || z < 2 || z >= 14) return 0;
                    return x < 8 ? 1 : (y < 8 ? 2 : 3);
                  }),
                  4, 0);
  const std::vector<std::int32_t> mats{1, 2, 3};
  auto sm = [&](std::initializer_list<std::array<int, 6>> boxes) {
    return single_manifold(v->tree, v->rooted, leaves_in(v->tree, boxes), mats, 0);
  };
  EXPECT_TRUE(sm({{7, 7, 7, 9, 9, 9}}));                       // a piece of the line
  EXPECT_TRUE(sm({{7, 7, 4, 9, 9, 12}}));                      // a longer piece
  EXPECT_FALSE(sm({{7, 7, 3, 9, 9, 5}, {7, 7, 10, 9, 9, 12}}));  // two pieces
  EXPECT_FALSE(sm({{3, 3, 7, 5, 5, 9}}));                      // none of it
}

// The reference: the interface's voxel faces inside the union as quads of
// global corner ids, judged by the general disk test (no lattice shortcuts).
bool reference_disk(const Voxels& v, const std::vector<std::int32_t>& leaves, Label A, Label B) {
  std::set<std::array<int, 3>> in;
  for (auto l : leaves) {
    const auto a = v.tree.anchor(static_cast<std::size_t>(l));
    const int s = v.tree.leaf_size(static_cast<std::size_t>(l));
    for (int z = 0; z < s; ++z)
      for (int y = 0; y < s; ++y)
        for (int x = 0; x < s; ++x) in.insert({a[0] + x, a[1] + y, a[2] + z});
  }
  const int n = v.tree.root_size() + 2;
  auto id = [&](int x, int y, int z) { return static_cast<std::int64_t>(x + 1) + n * (static_cast<std::int64_t>(y + 1) + n * (z + 1)); };
  std::set<std::array<std::int64_t, 4>> quads;
  for (const auto& p : in)
    for (int ax = 0; ax < 3; ++ax)
      for (int d : {-1, 1}) {
        std::array<int, 3> q = p;
        q[static_cast<std::size_t>(ax)] += d;
        const Label here = v.rooted.at({p[0], p[1], p[2]}), there = v.rooted.at({q[0], q[1], q[2]});
        if (!((here == A && there == B) || (here == B && there == A))) continue;
        std::array<int, 3> lo = p;
        if (d > 0) lo[static_cast<std::size_t>(ax)] += 1;
        const int b = (ax + 1) % 3, c = (ax + 2) % 3;
        std::array<std::int64_t, 4> quad{};
        const int db[4] = {0, 1, 1, 0}, dc[4] = {0, 0, 1, 1};
        for (int k = 0; k < 4; ++k) {
          std::array<int, 3> r = lo;
          r[static_cast<std::size_t>(b)] += db[k];
          r[static_cast<std::size_t>(c)] += dc[k];
          quad[static_cast<std::size_t>(k)] = id(r[0], r[1], r[2]);
        }
        quads.insert(quad);
      }
  return surface::disk_test({quads.begin(), quads.end()}).disk;
}

TEST(SingleManifold, TwoMaterialsAgreesWithTheGeneralDiskTestOnRandomImagesAndUnions) {
  // Random blobs of 3 labels (0 = background) in 8^3 voxels, 1-voxel leaves;
  // unions: random boxes of leaves, with random holes and extra leaves. The
  // lattice test (vertex link table, Euler characteristic, connectivity) must
  // agree with the general disk test on every one, disks and non-disks alike.
  std::mt19937 rng(20261215);
  int disks = 0, others = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int seeds = 3 + static_cast<int>(rng() % 6);
    std::vector<std::array<int, 4>> seed;
    for (int k = 0; k < seeds; ++k) seed.push_back({static_cast<int>(rng() % 8), static_cast<int>(rng() % 8), static_cast<int>(rng() % 8), static_cast<int>(rng() % 3)});
    auto v = voxels(image_of(8, [&](int x, int y, int z) -> Label {
                      int best = 0, bd = INT_MAX;
                      for (const auto& q : seed) {
                        const int d = (x - q[0]) * (x - q[0]) + (y - q[1]) * (y - q[1]) + (z - q[2]) * (z - q[2]);
                        if (d < bd) bd = d, best = q[3];
                      }
                      return static_cast<Label>(best);
                    }),
                    3, 0);
    for (int u = 0; u < 6; ++u) {
      int lo[3], hi[3];
      for (int k = 0; k < 3; ++k) {
        lo[k] = static_cast<int>(rng() % 8);
        hi[k] = std::min(8, lo[k] + 1 + static_cast<int>(rng() % 4));
      }
      std::vector<std::int32_t> leaves;
      for (int z = lo[2]; z < hi[2]; ++z)
        for (int y = lo[1]; y < hi[1]; ++y)
          for (int x = lo[0]; x < hi[0]; ++x)
            if (rng() % 6 != 0) leaves.push_back(static_cast<std::int32_t>(v->tree.find({x, y, z})));
      for (int e = static_cast<int>(rng() % 3); e > 0; --e)
        leaves.push_back(static_cast<std::int32_t>(v->tree.find({static_cast<int>(rng() % 8), static_cast<int>(rng() % 8), static_cast<int>(rng() % 8)})));
      sort_unique(leaves);
      if (leaves.empty()) continue;
      for (const auto& [A, B] : {std::pair<int, int>{kOutside, 1}, {1, 2}, {kOutside, 2}}) {
        const bool got = single_manifold(v->tree, v->rooted, leaves, {A, B}, 0);
        const bool want = reference_disk(*v, leaves, static_cast<Label>(A == kOutside ? 0 : A), static_cast<Label>(B));
        ASSERT_EQ(got, want) << "trial " << trial << " union " << u << " materials " << A << "," << B;
        (want ? disks : others) += 1;
      }
    }
  }
  // Both answers occur often enough for the comparison to mean something.
  EXPECT_GT(disks, 200);
  EXPECT_GT(others, 200);
}

TEST(SingleManifold, RefusesUnionsOfMoreThan32768Voxels) {
  // Material 1 in [16,48)^3 of a 64^3 image, leaves of 32^3 voxels. One leaf
  // (32768 voxels) holds a corner of the box: three squares, a disk. Two
  // leaves hold a lune of the box's surface, also a disk, but 65536 voxels:
  // refused, as documented.
  auto v = voxels(box_image(64, 16, 48), 6, 5);
  ASSERT_EQ(v->tree.size(), 8u);
  EXPECT_TRUE(single_manifold(v->tree, v->rooted, leaves_in(v->tree, {{0, 0, 0, 1, 1, 1}}), kBoxMats, 0));
  EXPECT_FALSE(single_manifold(v->tree, v->rooted, leaves_in(v->tree, {{0, 0, 0, 1, 1, 1}, {32, 0, 0, 33, 1, 1}}), kBoxMats, 0));
}

TEST(SingleManifold, LeafMembershipsAreTheLeavesWhoseClosedCubeHoldsTheVertex) {
  auto v = voxels(box_image(4, 0, 4), 2, 0);  // 4^3 one-voxel leaves
  // Half-voxel lattice: even coordinates are voxel corners, odd ones centres.
  const std::vector<L3> pts{{2, 2, 2}, {1, 1, 1}, {2, 1, 1}, {0, 0, 0}, {8, 8, 8}};
  auto s = make_state(pts, {}, {});
  LeafMemberships lm;
  lm.setup(*s, v->tree);
  std::vector<std::int32_t> u;
  lm.union_of(0, 0, u);
  EXPECT_EQ(u, leaves_in(v->tree, {{0, 0, 0, 2, 2, 2}}));  // a corner: 8 voxels
  lm.union_of(1, 1, u);
  EXPECT_EQ(u, leaves_in(v->tree, {{0, 0, 0, 1, 1, 1}}));  // a centre: 1
  lm.union_of(2, 2, u);
  EXPECT_EQ(u, leaves_in(v->tree, {{0, 0, 0, 2, 1, 1}}));  // a face centre: 2
  lm.union_of(3, 3, u);
  EXPECT_EQ(u, leaves_in(v->tree, {{0, 0, 0, 1, 1, 1}}));  // the root's corner: only the voxel inside
  lm.union_of(4, 4, u);
  EXPECT_EQ(u, leaves_in(v->tree, {{3, 3, 3, 4, 4, 4}}));  // the opposite corner
  lm.union_of(1, 2, u);
  EXPECT_EQ(u, leaves_in(v->tree, {{0, 0, 0, 2, 1, 1}}));  // union, sorted, unique
  lm.assign(1, leaves_in(v->tree, {{3, 3, 3, 4, 4, 4}}));  // replaces vertex 1's leaves
  lm.union_of(1, 1, u);
  EXPECT_EQ(u, leaves_in(v->tree, {{3, 3, 3, 4, 4, 4}}));
  lm.union_of(1, 3, u);
  EXPECT_EQ(u, leaves_in(v->tree, {{3, 3, 3, 4, 4, 4}, {0, 0, 0, 1, 1, 1}}));
}

TEST(SingleManifold, LeafMembershipsOfManyVerticesAreTheBruteForceOnes) {
  // More vertices than setup's chunk (65536), at random lattice points of a
  // tree of one- and two-voxel leaves: every list is the leaves of the voxels
  // whose closed cube holds the point, sorted, each once.
  auto v = voxels(box_image(8, 1, 3), 3, 1);
  std::vector<char> split(v->tree.size(), 0);
  for (std::size_t i = 0; i < split.size(); i += 3) split[i] = 1;
  v->tree = octree::split_leaves(v->tree, split);
  ASSERT_GT(v->tree.size(), 64u);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> c(0, 16);
  std::vector<L3> pts(150000);
  for (auto& p : pts) p = {c(rng), c(rng), c(rng)};
  auto s = make_state(pts, {}, {});
  LeafMemberships lm;
  lm.setup(*s, v->tree);
  std::vector<std::int32_t> u;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    std::vector<std::int32_t> want;
    for (int z = 0; z < 8; ++z)
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
          const int q[3] = {x, y, z};
          bool in = true;
          for (int a = 0; a < 3; ++a) in = in && 2 * q[a] <= pts[i][a] && pts[i][a] <= 2 * q[a] + 2;
          if (in) want.push_back(static_cast<std::int32_t>(v->tree.find_or_none({x, y, z})));
        }
    std::sort(want.begin(), want.end());
    want.erase(std::unique(want.begin(), want.end()), want.end());
    lm.union_of(static_cast<std::int32_t>(i), static_cast<std::int32_t>(i), u);
    ASSERT_EQ(u, want) << "vertex " << i << " at " << pts[i][0] << " " << pts[i][1] << " " << pts[i][2];
  }
}

// ===========================================================================
// The driver: an edge queued twice and popped in a row is tried once

namespace {
// The fill of `f` decimated twice: with `o`, and with o.*flag off.
struct TwoDecimations {
  fill::LatticeTets filled, with, without;
  decimate::Stats a, b;
};
TwoDecimations decimate_with_and_without(const Filled& f, decimate::Options o, bool decimate::Options::*flag) {
  TwoDecimations t;
  t.filled = fill::fill_octree(f.rf.tree, f.rf.analysis, 0, false);
  t.with = t.filled, t.without = t.filled;
  const decimate::Input in{&f.iso, &f.rf.rooted, &f.rf.tree, &f.rf.reference};
  t.a = decimate::decimate(t.with, in, o);
  o.*flag = false;
  t.b = decimate::decimate(t.without, in, o);
  return t;
}
void expect_same_mesh(const fill::LatticeTets& x, const fill::LatticeTets& y, std::size_t image) {
  EXPECT_EQ(x.points, y.points) << "image " << image;
  EXPECT_EQ(x.tets, y.tets) << "image " << image;
  EXPECT_EQ(x.labels, y.labels) << "image " << image;
}
}  // namespace


TEST(DecimationDriver, SkippingRepeatedEdgesChangesNoMesh) {
  // The same fill decimated with and without skipping an edge popped right
  // after itself: the same mesh and the same accepted collapses, with fewer
  // attempts. Skipping anything but an exact repeat (another edge of the same
  // length, or a repeat after an accepted collapse changed the stars) could
  // change the mesh.
  std::mt19937 rng(11);
  std::vector<Image3> images;
  images.push_back(image_of(14, [](int x, int y, int z) {  // three slabs and a ball: junctions, an outer boundary
    const int dx = x - 7, dy = y - 7, dz = z - 7;
    if (dx * dx + dy * dy + dz * dz <= 9) return Label(3);
    return static_cast<Label>(x < 2 || x > 11 ? 0 : 1 + (y + z > 13));
  }));
  for (int trial = 0; trial < 2; ++trial) {
    std::uniform_int_distribution<int> pick(0, 3);
    images.push_back(image_of(12, [&](int, int, int) { return static_cast<Label>(pick(rng)); }));
  }
  for (std::size_t k = 0; k < images.size(); ++k) {
    auto f = fill_image(images[k], 1.0);
    decimate::Options o;
    o.h_im = o.h_mi = 1.0;
    o.max_edge = 2.5;  // the edge-length rule refuses too
    const TwoDecimations t = decimate_with_and_without(*f, o, &decimate::Options::skip_repeats);
    const decimate::Stats &a = t.a, &b = t.b;
    expect_same_mesh(t.with, t.without, k);
    EXPECT_GT(a.repeats_skipped, 0) << "image " << k << ": nothing was skipped";
    EXPECT_EQ(b.repeats_skipped, 0);
    EXPECT_EQ(a.accepted, b.accepted) << "image " << k;
    EXPECT_LT(a.attempts, b.attempts) << "image " << k;
    // Every refusal of the skipping run is one the other run made too.
    EXPECT_LE(a.rejected_quality, b.rejected_quality);
    EXPECT_LE(a.rejected_edge_length, b.rejected_edge_length);
    EXPECT_LE(a.rejected_stratum, b.rejected_stratum);
    EXPECT_LE(a.rejected_link, b.rejected_link);
    EXPECT_LE(a.rejected_manifold, b.rejected_manifold);
    EXPECT_LE(a.rejected_mesh_to_image, b.rejected_mesh_to_image);
    EXPECT_LE(a.rejected_image_to_mesh, b.rejected_image_to_mesh);
    EXPECT_LE(a.rejected_embedding, b.rejected_embedding);
  }
}

// ===========================================================================
// The driver: blocks where nothing changed are passed over

TEST(QuietBlocks, AQuietBlockHasNoLaterChangeWithinReachAndNoLongEdge) {
  // A 4x4x4 grid of buckets, every one tried at 100 and changed at 50.
  const std::int32_t n = 4;
  std::vector<decimate::BucketSummary> sm(64);
  for (auto& b : sm) b.add(50, 100, 3);
  auto at = [&](int x, int y, int z) -> decimate::BucketSummary& { return sm[static_cast<std::size_t>(x + n * (y + n * z))]; };
  EXPECT_TRUE(decimate::block_is_quiet(sm, n, 1, 1, 1, 4));
  EXPECT_TRUE(decimate::block_is_quiet(sm, n, 0, 0, 0, 3));  // at the grid's corner; an edge as long as the margin
  EXPECT_FALSE(decimate::block_is_quiet(sm, n, 1, 1, 1, 2)) << "an edge longer than the margin defers its vertex";
  // A change after the block's earliest try, in each of the 27 buckets around it.
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        auto& b = at(2 + dx, 2 + dy, 2 + dz);
        const auto keep = b;
        b.add(101, 100, 0);
        EXPECT_FALSE(decimate::block_is_quiet(sm, n, 2, 2, 2, 4)) << dx << " " << dy << " " << dz;
        b = keep;
      }
  // Changes two buckets away are out of every region around (2, 2, 2)'s cube.
  at(0, 0, 0).add(500, 500, 0);
  EXPECT_TRUE(decimate::block_is_quiet(sm, n, 2, 2, 2, 4));
  // A vertex of the block tried before the latest change around it.
  at(1, 1, 1).add(0, 40, 0);
  EXPECT_FALSE(decimate::block_is_quiet(sm, n, 1, 1, 1, 4));
  EXPECT_TRUE(decimate::block_is_quiet(sm, n, 3, 3, 3, 4));
  // Only a change later than the try counts (the driver pushes an edge when changed > tried).
  decimate::BucketSummary eq;
  eq.add(70, 70, 0);
  EXPECT_TRUE(decimate::block_is_quiet({eq}, 1, 0, 0, 0, 1));
}

TEST(DecimationDriver, PassingOverQuietBlocksChangesNoMesh) {
  // The same fill decimated with and without passing over quiet blocks, on
  // small blocks (many sweeps, many interfaces): the same mesh, and the very
  // same attempts (a quiet block would have tried nothing), with fewer blocks
  // visited. Passing over a block that would have deferred a vertex (an edge
  // longer than the margin), or one beside a change, could change the mesh.
  std::vector<Image3> images;
  for (const char* name : {"nested", "voronoi", "pinches", "linked_tori"}) {
    auto im = make_phantom(name, 28);
    ASSERT_TRUE(im.ok());
    images.push_back(std::get<Image3>(im.value()));
  }
  images.push_back(blocky_random_image(5, 24, 3));
  images.push_back(blocky_random_image(9, 20, 1));
  // Two where blocks judged quiet at the start of a sweep were not, after an
  // earlier phase of it collapsed edges beside them (found by a search).
  images.push_back(blocky_random_image(1, 20, 3));
  images.push_back(blocky_random_image(23, 24, 2));
  std::int64_t quiet = 0;
  for (std::size_t k = 0; k < images.size(); ++k) {
    auto f = fill_image(images[k], 1.0);
    decimate::Options o;
    o.h_im = o.h_mi = 1.0;
    o.block_voxels = 8;
    const TwoDecimations t = decimate_with_and_without(*f, o, &decimate::Options::skip_quiet_blocks);
    const decimate::Stats &a = t.a, &b = t.b;
    expect_same_mesh(t.with, t.without, k);
    EXPECT_EQ(a.attempts, b.attempts) << "image " << k;
    EXPECT_EQ(a.accepted, b.accepted) << "image " << k;
    EXPECT_EQ(a.deferred, b.deferred) << "image " << k;
    EXPECT_EQ(a.rejected_quality, b.rejected_quality) << "image " << k;
    EXPECT_EQ(a.passes, b.passes) << "image " << k;
    // Not only as many attempts: the same ones in each pass (a block passed
    // over when it should have tried an edge tries it later, if at all).
    EXPECT_EQ(a.attempts_per_pass, b.attempts_per_pass) << "image " << k;
    EXPECT_EQ(b.blocks_quiet, 0);
    EXPECT_EQ(a.blocks_visited + a.blocks_quiet, b.blocks_visited) << "image " << k;
    quiet += a.blocks_quiet;
    // Every block judged quiet, visited all the same: none pushes an edge or
    // defers a vertex (judging from stale summaries, after an earlier phase of
    // the sweep collapsed edges beside it, would).
    fill::LatticeTets checked = t.filled;
    o.check_quiet_blocks = true;
    const auto c = decimate::decimate(checked, {&f->iso, &f->rf.rooted, &f->rf.tree, &f->rf.reference}, o);
    EXPECT_EQ(c.quiet_misjudged, 0) << "image " << k << ": of " << c.blocks_quiet << " quiet blocks";
    EXPECT_GT(c.blocks_quiet, 0) << "image " << k;  // (not as many as `a`'s: a visit renews the stamps)
    expect_same_mesh(checked, t.without, k);
  }
  EXPECT_GT(quiet, 0) << "no block was ever passed over";
}

// ===========================================================================
// mesh_state: faces_of (ranked link) against faces_of_hashed

namespace {
// Every star's faces from both paths, compared field by field (they must be
// the same faces in the same order: the rules and the driver read them in
// order). Returns the stars compared.
std::size_t expect_same_faces(const State& s) {
  FaceScratch ranked, hashed;  // each its own scratch, reused across stars as the driver does
  std::vector<std::int32_t> tv;
  std::vector<Face> a, b;
  std::size_t stars = 0;
  for (std::size_t v = 0; v < s.pts.size(); ++v) {
    tets_of(s, static_cast<std::int32_t>(v), tv);
    if (tv.empty()) continue;
    faces_of(s, static_cast<std::int32_t>(v), tv, a, ranked);
    faces_of_hashed(s, static_cast<std::int32_t>(v), tv, b, hashed);
    ++stars;
    EXPECT_EQ(a.size(), b.size()) << "vertex " << v;
    if (a.size() != b.size()) continue;
    for (std::size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k].x, b[k].x) << v << " " << k;
      EXPECT_EQ(a[k].y, b[k].y) << v << " " << k;
      EXPECT_EQ(a[k].l0, b[k].l0) << v << " " << k;
      EXPECT_EQ(a[k].l1, b[k].l1) << v << " " << k;
      EXPECT_EQ(a[k].t0, b[k].t0) << v << " " << k;
    }
  }
  return stars;
}

// Apex 0 and two poles over a ring of m vertices: the apex's link has m + 2
// vertices, and its star 2m tetrahedra.
std::unique_ptr<State> ring_fan(int m) {
  std::vector<L3> pts{{0, 0, 0}, {0, 0, 8}, {0, 0, -8}};
  for (int k = 0; k < m; ++k) {
    const double a = 2 * std::numbers::pi * k / m;
    pts.push_back({static_cast<std::int32_t>(std::lround(1000 * std::cos(a))), static_cast<std::int32_t>(std::lround(1000 * std::sin(a))), 0});
  }
  std::vector<Cell> tets;
  std::vector<std::int32_t> labels;
  for (int k = 0; k < m; ++k) {
    const std::int32_t r0 = 3 + k, r1 = 3 + (k + 1) % m;
    tets.push_back(orient_cell(pts, {0, 1, r0, r1}));
    tets.push_back(orient_cell(pts, {0, 2, r1, r0}));
    labels.push_back(1 + k % 3), labels.push_back(2);
  }
  return make_state(pts, tets, labels);
}
}  // namespace

TEST(MeshState, RankedFacesAreTheHashedOnesOnEveryStar) {
  // Filled and decimated meshes of a box, random labels and a torus (decimated
  // stars have dead tetrahedra in their lists and links of many sizes).
  const std::vector<Image3> images = {box_image(12, 3, 9), blocky_random_image(5, 12, 1),
                                      std::get<Image3>(make_phantom("torus", 20).value())};
  for (const Image3& im : images)
    for (bool decimated : {false, true}) {
      auto f = fill_image(im, 1.0, decimated);
      EXPECT_GT(expect_same_faces(*f->s), decimated ? 5u : 100u);
    }
  // Links of 63 and 64 vertices take the ranked path, of 65 and 100 the hashed one.
  for (int m : {61, 62, 63, 98}) {
    auto s = ring_fan(m);
    EXPECT_EQ(expect_same_faces(*s), s->pts.size());
    std::vector<std::int32_t> tv;
    std::vector<Face> faces;
    FaceScratch fs;
    tets_of(*s, 0, tv);
    faces_of(*s, 0, tv, faces, fs);
    EXPECT_EQ(faces.size(), static_cast<std::size_t>(3 * m));  // m to each pole, m around the ring
    EXPECT_TRUE(std::is_sorted(faces.begin(), faces.end(), [](const Face& p, const Face& q) {
      return p.x != q.x ? p.x < q.x : p.y < q.y;
    }));
  }
}
