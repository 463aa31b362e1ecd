// The fill (HORD §3.2): the stencil enumeration that proves the angle bound,
// and hord mesh --no-decimate on phantoms and random images.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "fill/fill.hpp"
#include "hord/iso_grid.hpp"
#include "surface/refine.hpp"
#include "geometry/predicates.hpp"
#include "hord/mesher.hpp"
#include "hord/phantom.hpp"

using namespace hord;

namespace {
using I3 = std::array<std::int64_t, 3>;
using geom::i128;

I3 sub(const I3& a, const I3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
I3 cross(const I3& a, const I3& b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
i128 dot(const I3& a, const I3& b) { return i128(a[0]) * b[0] + i128(a[1]) * b[1] + i128(a[2]) * b[2]; }

// Exactly: is every dihedral angle of tetrahedron t >= arccos(sqrt(num/den))?
// With outward normals n_k, n_l of the two faces at an edge, cos(angle) =
// -n_k.n_l / (|n_k||n_l|); the angle is at least the bound iff -n_k.n_l <= 0 or
// den * (n_k.n_l)^2 <= num * |n_k|^2 |n_l|^2. Returns the number of angles
// exactly at the bound through `equal`.
bool dihedrals_at_least(const std::array<I3, 4>& t, i128 num, i128 den, int* equal) {
  static const int F[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  std::array<I3, 4> n;
  for (int k = 0; k < 4; ++k) n[k] = cross(sub(t[F[k][1]], t[F[k][0]]), sub(t[F[k][2]], t[F[k][0]]));
  for (int k = 0; k < 4; ++k)
    for (int l = k + 1; l < 4; ++l) {
      const i128 d = dot(n[k], n[l]);
      if (-d <= 0) continue;
      const i128 lhs = den * d * d, rhs = num * dot(n[k], n[k]) * dot(n[l], n[l]);
      if (lhs > rhs) return false;
      if (lhs == rhs) ++*equal;
    }
  return true;
}

// The perimeter of a face [0,4]^2 in its plane (P maps (u, v) to the point),
// corners in ring order with the midpoints of the sides in bit set `mids`.
template <class Plane>
std::vector<I3> face_ring(const Plane& P, int mids) {
  static constexpr int corner[4][2] = {{0, 0}, {4, 0}, {4, 4}, {0, 4}};
  std::vector<I3> ring;
  for (int k = 0; k < 4; ++k) {
    const int n = (k + 1) % 4;
    ring.push_back(P(corner[k][0], corner[k][1]));
    if ((mids >> k) & 1) ring.push_back(P((corner[k][0] + corner[n][0]) / 2, (corner[k][1] + corner[n][1]) / 2));
  }
  return ring;
}
}  // namespace

TEST(FillStencils, EveryTetrahedronHasDihedralsAtLeast35Degrees) {
  // A leaf [0,4]^3 in half-voxel units (two voxels), centre (2,2,2). Each face
  // is either one minimal face fanned from its centre over its corners and any
  // subset of its four side midpoints, or four sub-faces (the neighbour across
  // is smaller) each fanned from its own centre over its four corners. With the
  // next test's, these are all the tetrahedra fill_octree creates (edge
  // midpoints exist only on full edges of every leaf around them, so quarter
  // points never occur).
  const I3 C{2, 2, 2};
  int tets = 0, at_bound = 0;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int b = (axis + 1) % 3, c = (axis + 2) % 3;
      auto P = [&](int u, int v) {  // point of this face at (u, v) in its plane
        I3 p{};
        p[static_cast<std::size_t>(axis)] = side * 4;
        p[static_cast<std::size_t>(b)] = u;
        p[static_cast<std::size_t>(c)] = v;
        return p;
      };
      auto fan = [&](const I3& centre, const std::vector<I3>& ring) {
        for (std::size_t k = 0; k < ring.size(); ++k) {
          std::array<I3, 4> t{C, centre, ring[k], ring[(k + 1) % ring.size()]};
          if (geom::orient3d(t[0], t[1], t[2], t[3]) < 0) std::swap(t[2], t[3]);
          ASSERT_GT(geom::orient3d(t[0], t[1], t[2], t[3]), 0);
          // cos^2(35.26439°) = 2/3
          ASSERT_TRUE(dihedrals_at_least(t, 2, 3, &at_bound));
          ++tets;
        }
      };
      for (int mids = 0; mids < 16; ++mids) fan(P(2, 2), face_ring(P, mids));
      for (int q = 0; q < 4; ++q) {
        const int u0 = (q & 1) * 2, v0 = (q >> 1) * 2;
        fan(P(u0 + 1, v0 + 1), {P(u0, v0), P(u0 + 2, v0), P(u0 + 2, v0 + 2), P(u0, v0 + 2)});
      }
    }
  EXPECT_EQ(tets, 6 * (16 * 4 + 32 + 4 * 4));  // 16 ring choices with 4..8 sectors (sum 96), plus 16 sub-face sectors
  EXPECT_GT(at_bound, 0);  // the bound is attained (sub-face fans): 35.26° is sharp
  // And a quarter point on a face's own fan would break it (why the fill avoids them).
  int dummy = 0;
  std::array<I3, 4> bad{C, I3{2, 2, 0}, I3{0, 0, 0}, I3{1, 0, 0}};
  if (geom::orient3d(bad[0], bad[1], bad[2], bad[3]) < 0) std::swap(bad[2], bad[3]);
  EXPECT_FALSE(dihedrals_at_least(bad, 2, 3, &dummy));
  // 19.47° = arccos(sqrt(8/9)) still holds for every stencil tet above, a fortiori.
}

TEST(FillStencils, PlainFacesAndCornerConesKeep35Degrees) {
  // The economies' tetrahedra in a leaf [0,4]^3: the centre (2,2,2) coned over
  // a plain side split by its lowest corner's diagonal, or over four plain
  // quarter faces (the neighbour across is smaller) each split so; and a corner
  // apex ((0,0,0) or (4,4,4)) coned over a far side drawn any way cone_apex
  // allows: plain, four plain quarters, or one fan over any subset of side
  // midpoints. Every one keeps the stencil bound.
  int tets = 0, at_bound = 0;
  auto check = [&](std::array<I3, 4> t) {
    if (geom::orient3d(t[0], t[1], t[2], t[3]) < 0) std::swap(t[2], t[3]);
    ASSERT_GT(geom::orient3d(t[0], t[1], t[2], t[3]), 0);
    ASSERT_TRUE(dihedrals_at_least(t, 2, 3, &at_bound));
    ++tets;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int b = (axis + 1) % 3, c = (axis + 2) % 3;
      auto P = [&](int u, int v) {
        I3 p{};
        p[static_cast<std::size_t>(axis)] = side * 4;
        p[static_cast<std::size_t>(b)] = u;
        p[static_cast<std::size_t>(c)] = v;
        return p;
      };
      const I3 centre{2, 2, 2}, corner = side ? I3{0, 0, 0} : I3{4, 4, 4};  // the corner apex off this side
      for (const I3& apex : {centre, corner}) {
        auto split = [&](int u0, int v0, int w) {  // square [u0,u0+w]x[v0,v0+w], diagonal from its lowest corner
          check({apex, P(u0, v0), P(u0 + w, v0), P(u0 + w, v0 + w)});
          check({apex, P(u0, v0), P(u0 + w, v0 + w), P(u0, v0 + w)});
        };
        split(0, 0, 4);
        for (int q = 0; q < 4; ++q) split((q & 1) * 2, (q >> 1) * 2, 2);
        if (apex == centre) continue;  // the centre's fans: the test above
        for (int mids = 0; mids < 16; ++mids) {
          const std::vector<I3> ring = face_ring(P, mids);
          for (std::size_t k = 0; k < ring.size(); ++k) check({apex, P(2, 2), ring[k], ring[(k + 1) % ring.size()]});
        }
      }
    }
  EXPECT_EQ(tets, 6 * (10 + 10 + 96));
  // And why a quarter face on a far side must be plain: the corner's cone over
  // a quarter fan breaks the bound.
  int dummy = 0;
  std::array<I3, 4> bad{I3{0, 0, 0}, I3{4, 3, 3}, I3{4, 4, 4}, I3{4, 2, 4}};  // 30.96°
  if (geom::orient3d(bad[0], bad[1], bad[2], bad[3]) < 0) std::swap(bad[2], bad[3]);
  EXPECT_FALSE(dihedrals_at_least(bad, 2, 3, &dummy));
}

TEST(FillRules, ConeApex) {
  using fill::Apex;
  using fill::SideFace;
  auto six = [](SideFace lo, SideFace hi) { return std::vector<SideFace>{lo, lo, lo, hi, hi, hi}; };
  const SideFace plain_lo{false, true, true}, plain_hi{true, true, true};
  EXPECT_EQ(fill::cone_apex(six(plain_lo, plain_hi), true), Apex::lowest_corner);   // the Kuhn cube
  EXPECT_EQ(fill::cone_apex(six(plain_lo, plain_hi), false), Apex::centre);         // two materials keep the centre
  EXPECT_EQ(fill::cone_apex(six(plain_lo, {true, true, false}), true), Apex::lowest_corner);  // fans on the far sides
  EXPECT_EQ(fill::cone_apex(six({false, true, false}, plain_hi), true), Apex::highest_corner);  // a fan at the lowest corner
  EXPECT_EQ(fill::cone_apex(six({false, true, false}, {true, true, false}), true), Apex::centre);
  // Quarter faces: plain ones may be far sides, never sides through the apex.
  std::vector<SideFace> q{plain_lo, plain_lo, plain_lo, plain_hi, plain_hi};
  for (int k = 0; k < 4; ++k) q.push_back({true, false, true});
  EXPECT_EQ(fill::cone_apex(q, true), Apex::lowest_corner);
  q.back().plain = false;  // one quarter fan on a far side: too flat from the corner
  EXPECT_EQ(fill::cone_apex(q, true), Apex::centre);
  std::vector<SideFace> low_quarters{plain_lo, plain_lo, plain_hi, plain_hi, plain_hi};
  for (int k = 0; k < 4; ++k) low_quarters.push_back({false, false, true});
  EXPECT_EQ(fill::cone_apex(low_quarters, true), Apex::highest_corner);
}

TEST(Fill, EveryLeafsTetrahedraTileItsCube) {
  // On real trees (phantoms at several bounds), each leaf's tetrahedra, with
  // the background kept, fill exactly its cube: positive volumes that sum to
  // the cube's, and a boundary (the faces used once) on the cube's surface
  // whose area is the cube's. With the mesh-wide conformity that `hord check`
  // asserts, the fill is a triangulation of the root.
  std::int64_t corner_cones = 0, centres = 0;
  for (const char* name : {"ball", "voronoi", "pinches", "cavity"}) {
    auto im = make_phantom(name, 24);
    const IsoGrid<3> iso = make_iso_grid(std::get<Image3>(im.value()));
    for (double h : {0.0, 1.0}) {
      surface::RefineOptions ro;
      ro.h_im = ro.h_mi = h;
      const auto rf = surface::refine(iso, ro);
      std::vector<fill::LeafTet> tets;
      for (std::size_t i = 0; i < rf.tree.size(); ++i) {
        tets.clear();
        fill::leaf_tets(rf.tree, rf.analysis, i, 0, true, std::numeric_limits<double>::infinity(), tets);
        const auto a = rf.tree.anchor(i);
        const std::int64_t side = 2 * rf.tree.leaf_size(i);
        const I3 lo{2 * a[0], 2 * a[1], 2 * a[2]};
        bool centre = false;
        i128 volume6 = 0;
        std::map<std::array<I3, 3>, int> faces;
        for (const auto& t : tets) {
          std::array<I3, 4> v;
          for (int k = 0; k < 4; ++k) v[k] = {t.v[k][0], t.v[k][1], t.v[k][2]};
          for (const auto& p : v) centre |= p == I3{lo[0] + side / 2, lo[1] + side / 2, lo[2] + side / 2};
          const i128 o = geom::orient3d_value(v[0], v[1], v[2], v[3]);
          ASSERT_NE(o, 0) << name << " leaf " << i;
          volume6 += o < 0 ? -o : o;
          for (int skip = 0; skip < 4; ++skip) {
            std::array<I3, 3> f;
            int m = 0;
            for (int k = 0; k < 4; ++k)
              if (k != skip) f[static_cast<std::size_t>(m++)] = v[static_cast<std::size_t>(k)];
            std::sort(f.begin(), f.end());
            ++faces[f];
          }
        }
        ASSERT_EQ(volume6, i128(6) * side * side * side) << name << " leaf " << i;
        i128 area2 = 0;  // twice the boundary's area, via |cross| along the face's axis
        for (const auto& [f, k] : faces) {
          ASSERT_LE(k, 2) << name << " leaf " << i;
          if (k == 2) continue;
          int axis = -1;
          for (int d = 0; d < 3; ++d)
            if (f[0][d] == f[1][d] && f[1][d] == f[2][d] && (f[0][d] == lo[d] || f[0][d] == lo[d] + side)) axis = d;
          ASSERT_GE(axis, 0) << name << " leaf " << i << ": an unmatched face inside the cube";
          const I3 n = cross(sub(f[1], f[0]), sub(f[2], f[0]));
          area2 += n[static_cast<std::size_t>(axis)] < 0 ? -n[static_cast<std::size_t>(axis)] : n[static_cast<std::size_t>(axis)];
        }
        ASSERT_EQ(area2, i128(2) * 6 * side * side) << name << " leaf " << i;
        (centre ? centres : corner_cones) += 1;
      }
    }
  }
  EXPECT_GT(corner_cones, 0);  // both kinds occur
  EXPECT_GT(centres, 0);
}

namespace {
MeshOptions no_decimate(double h) {
  MeshOptions o;
  o.decimate = false;
  o.h_im = o.h_mi = h;
  o.angle = 35.26;
  return o;
}
std::string failures(const CheckReport& r) {
  std::string s;
  for (const auto& f : r.failures) s += f + "\n";
  return s;
}
}  // namespace

TEST(Fill, PhantomsPassCheck) {
  for (const auto& p : phantom_catalogue()) {
    if (p.dim != 3) continue;
    auto im = make_phantom(p.name, 28);
    for (double h : {0.0, 1.0, 2.0}) {
      auto r = make_mesh(std::get<Image3>(im.value()), no_decimate(h));
      ASSERT_TRUE(r.ok()) << r.error();
      ASSERT_TRUE(r->verification.has_value());
      EXPECT_TRUE(r->verification->passed()) << p.name << " H=" << h << "\n" << failures(*r->verification);
      EXPECT_GE(r->verification->quality.min_angle, 35.26);
    }
  }
}

TEST(Fill, RandomImagesPassCheck) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 6 + trial % 6;
    Image3 im;
    im.dims = {n, n, n};
    im.labels.resize(static_cast<std::size_t>(n * n * n));
    std::uniform_int_distribution<int> pick(0, 2 + trial % 3);
    // Blocky noise: random labels on a coarse grid, refined, with random specks.
    const int cs = 1 + trial % 3;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          std::mt19937 cell(static_cast<unsigned>(trial * 7919 + (x / cs) * 131 + (y / cs) * 17 + (z / cs)));
          Label l = static_cast<Label>(pick(cell));
          if (std::uniform_int_distribution<int>(0, 19)(rng) == 0) l = static_cast<Label>(pick(rng));
          im.labels[static_cast<std::size_t>(x + n * (y + n * z))] = l;
        }
    bool any = false;
    for (auto l : im.labels) any |= l != 0;
    if (!any) continue;
    const double h = static_cast<double>(trial % 3);
    auto r = make_mesh(im, no_decimate(h));
    ASSERT_TRUE(r.ok()) << r.error();
    EXPECT_TRUE(r->verification->passed()) << "trial " << trial << " H=" << h << "\n" << failures(*r->verification);
  }
}

TEST(Fill, IdenticalForOneAndTwoThreads) {
  auto im = make_phantom("voronoi", 28);
  const auto& image = std::get<Image3>(im.value());
  Mesh<3> a, b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    a = make_mesh(image, no_decimate(1.0))->mesh;
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    b = make_mesh(image, no_decimate(1.0))->mesh;
  }
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.cells, b.cells);
  EXPECT_EQ(a.labels, b.labels);
}

TEST(Fill, FramesAndBackground) {
  auto im = make_phantom("nested", 20);
  auto image = std::get<Image3>(im.value());
  image.frame.spacing = {0.8, 0.8, 2.0};
  image.frame.origin = {-5, 3, 100};
  image.frame.direction = {-1, 0, 0, 0, 1, 0, 0, 0, 1};  // mirrored
  auto r = make_mesh(image, no_decimate(1.0));
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_TRUE(r->verification->passed()) << failures(*r->verification);
  EXPECT_EQ(r->verification->validity.inverted, 0);
  MeshOptions kb = no_decimate(1.0);
  kb.keep_background = true;
  auto rb = make_mesh(std::get<Image3>(im.value()), kb);
  ASSERT_TRUE(rb.ok());
  bool has_bg = false;
  for (auto l : rb->mesh.labels) has_bg |= l == 0;
  EXPECT_TRUE(has_bg);
  EXPECT_TRUE(rb->verification->passed()) << failures(*rb->verification);
}

TEST(Fill, RejectsAnglesAboveTheStencilBound) {
  auto im = make_phantom("ball", 16);
  MeshOptions o = no_decimate(1.0);
  o.angle = 36.0;
  EXPECT_FALSE(make_mesh(std::get<Image3>(im.value()), o).ok());
}
