// The element-size bound (--max-edge): the leaf bound of the octree, the
// decimation's edge-length rule, hord check's edge report, and meshes that keep
// every guarantee with every edge within the bound (2D and 3D, voxels and mm).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "decimate/edge_length_rule.hpp"
#include "hord/check.hpp"
#include "hord/mesher.hpp"
#include "hord/phantom.hpp"
#include "surface/size_splits.hpp"

using namespace hord;

namespace {

// Longest edge of a mesh in world units, straight from the points.
template <int D>
double longest_edge(const Mesh<D>& m) {
  double best = 0;
  for (const auto& c : m.cells)
    for (int i = 0; i <= D; ++i)
      for (int j = i + 1; j <= D; ++j) {
        double l2 = 0;
        for (int a = 0; a < D; ++a) {
          const double d = m.points[static_cast<std::size_t>(c[static_cast<std::size_t>(i)])][a] -
                           m.points[static_cast<std::size_t>(c[static_cast<std::size_t>(j)])][a];
          l2 += d * d;
        }
        best = std::max(best, std::sqrt(l2));
      }
  return best;
}

std::string failures(const CheckReport& r) {
  std::string s;
  for (const auto& f : r.failures) s += f + "\n";
  return s;
}

template <int D>
MeshResultOf<D> mesh_with(const LabelImage<D>& im, std::optional<double> max_edge, bool decimate = true, double h = 1.0,
                          bool mm = false, bool keep_background = false) {
  MeshOptions o;
  o.angle = 15;
  o.h_im = o.h_mi = h;
  o.max_edge = max_edge;
  o.mm = mm;
  o.decimate = decimate;
  o.keep_background = keep_background;
  auto r = make_mesh(im, o);
  EXPECT_TRUE(r.ok()) << r.error();
  return r.ok() ? std::move(r.value()) : MeshResultOf<D>{};
}

Image3 phantom3(const char* name, int size) { return std::get<Image3>(make_phantom(name, size).value()); }
Image2 phantom2(const char* name, int size) { return std::get<Image2>(make_phantom(name, size).value()); }

}  // namespace

TEST(MaxEdge, LeafLevelIsTheLargestPowerOfTwoWithin) {
  EXPECT_EQ(surface::max_leaf_level(0.5), -1);
  EXPECT_EQ(surface::max_leaf_level(0.999), -1);
  EXPECT_EQ(surface::max_leaf_level(std::nan("")), -1);
  EXPECT_EQ(surface::max_leaf_level(1.0), 0);
  EXPECT_EQ(surface::max_leaf_level(1.99), 0);
  EXPECT_EQ(surface::max_leaf_level(2.0), 1);
  EXPECT_EQ(surface::max_leaf_level(7.9), 2);
  EXPECT_EQ(surface::max_leaf_level(8.0), 3);
  EXPECT_EQ(surface::max_leaf_level(16.5), 4);
}

TEST(MaxEdge, OnlyFilledLeavesAboveTheLevelSplit) {
  octree::LabelSet bg, mat, two;
  bg.add(0);
  mat.add(3);
  two.add(0), two.add(3);
  EXPECT_FALSE(surface::too_large(5, mat, -1, 0, false));  // no bound
  EXPECT_FALSE(surface::too_large(2, mat, 2, 0, false));   // at the level
  EXPECT_TRUE(surface::too_large(3, mat, 2, 0, false));
  EXPECT_TRUE(surface::too_large(3, two, 2, 0, false));
  EXPECT_FALSE(surface::too_large(3, bg, 2, 0, false));    // not filled: keeps its size
  EXPECT_TRUE(surface::too_large(3, bg, 2, 0, true));      // output with --keep-background
}

TEST(MaxEdge, EdgeLengthRuleIsExactOnTheLattice) {
  const auto none = decimate::EdgeLengthRule::at_most(std::nullopt);
  EXPECT_FALSE(none.active());
  EXPECT_TRUE(none.ok(std::array<std::int32_t, 3>{0, 0, 0}, std::array<std::int32_t, 3>{1 << 20, 0, 0}));
  // 3 voxels = 6 half-voxel units: (6,0,0) is exactly at the bound, (6,1,0) beyond it.
  const auto r = decimate::EdgeLengthRule::at_most(3.0);
  EXPECT_TRUE(r.active());
  EXPECT_EQ(r.max_len2, 36);
  EXPECT_TRUE(r.ok(std::array<std::int32_t, 3>{0, 0, 0}, std::array<std::int32_t, 3>{6, 0, 0}));
  EXPECT_TRUE(r.ok(std::array<std::int32_t, 3>{1, 1, 1}, std::array<std::int32_t, 3>{5, 5, 3}));  // 16+16+4
  EXPECT_FALSE(r.ok(std::array<std::int32_t, 3>{0, 0, 0}, std::array<std::int32_t, 3>{6, 1, 0}));
  EXPECT_TRUE(r.ok(std::array<std::int32_t, 2>{0, 0}, std::array<std::int32_t, 2>{-6, 0}));
  EXPECT_FALSE(r.ok(std::array<std::int32_t, 2>{0, 0}, std::array<std::int32_t, 2>{5, 4}));  // 41 > 36
  // sqrt(2) voxels: 4 * 2 = 8 (rounding must not lose the diagonal of a unit square).
  EXPECT_EQ(decimate::EdgeLengthRule::at_most(std::sqrt(2.0)).max_len2, 8);
}

TEST(MaxEdge, FilledMeshWithinTheBoundAndTight) {
  // Without decimation the longest edge is the largest filled leaf's (for a
  // ball much wider than the bound, the largest power of two L within it), or
  // the fill's diagonals of such a leaf where they fit: a plain face's L*sqrt(2),
  // a Kuhn cube's L*sqrt(3).
  const Image3 im = phantom3("ball", 40);
  for (double s : {2.0, 4.0, 6.0}) {
    const auto r = mesh_with(im, s, false);
    ASSERT_TRUE(r.verification);
    EXPECT_TRUE(r.verification->passed()) << failures(*r.verification);
    const double L = std::ldexp(1.0, surface::max_leaf_level(s));
    double expect = L;
    for (double d : {L * std::sqrt(2.0), L * std::sqrt(3.0)})
      if (d <= s) expect = d;
    EXPECT_NEAR(longest_edge(r.mesh), expect, 1e-9) << "S=" << s;
    EXPECT_NEAR(r.verification->edges.max_voxels, expect, 1e-9);
    EXPECT_GT(r.octree.split_size, 0);
  }
}

TEST(MaxEdge, DecimatedPhantomsKeepEveryGuaranteeWithinTheBound) {
  for (const char* name : {"nested", "voronoi", "torus", "pinches", "cavity"}) {
    const Image3 im = phantom3(name, 28);
    const auto free = mesh_with(im, std::nullopt);
    for (double s : {1.0, 2.5, 4.0}) {
      const auto r = mesh_with(im, s);
      ASSERT_TRUE(r.verification);
      EXPECT_TRUE(r.verification->passed()) << name << " S=" << s << "\n" << failures(*r.verification);
      EXPECT_LE(longest_edge(r.mesh), s * (1 + 1e-12)) << name << " S=" << s;
      EXPECT_LE(r.verification->edges.max_voxels, s * (1 + 1e-12));
      EXPECT_GE(r.mesh.cells.size(), free.mesh.cells.size()) << name;
      // It still decimates.
      EXPECT_LT(static_cast<std::int64_t>(r.mesh.cells.size()), r.filled_cells) << name << " S=" << s;
    }
    // The unbounded mesh of these phantoms has longer edges: the bound is not idle.
    EXPECT_GT(free.verification->edges.max_voxels, 4.0) << name;
  }
}

TEST(MaxEdge, RandomAnisotropicImagesInMm) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 6; ++trial) {
    const int n = 10 + trial;
    Image3 im;
    im.dims = {n, n + 1, n - 2};
    im.frame.spacing = {0.5, 0.5 + 0.25 * (trial % 3), 1.0};
    im.labels.resize(static_cast<std::size_t>(im.dims[0] * im.dims[1] * im.dims[2]));
    std::uniform_int_distribution<int> pick(0, 2);
    for (std::size_t i = 0; i < im.labels.size(); ++i) {
      const int x = static_cast<int>(i % static_cast<std::size_t>(n)) / 3;
      const int y = static_cast<int>((i / static_cast<std::size_t>(n)) % static_cast<std::size_t>(n + 1)) / 3;
      std::mt19937 cell(static_cast<unsigned>(trial * 7919 + x * 31 + y * 7 + static_cast<int>(i / static_cast<std::size_t>(n * (n + 1))) / 3));
      im.labels[i] = static_cast<Label>(pick(cell));
    }
    const double s_mm = 1.5 + 0.5 * trial;  // 3..8 voxels of 0.5 mm
    const auto r = mesh_with(im, s_mm, true, 1.0, true);
    ASSERT_TRUE(r.verification);
    EXPECT_TRUE(r.verification->passed()) << "trial " << trial << "\n" << failures(*r.verification);
    EXPECT_LE(longest_edge(r.mesh), s_mm * (1 + 1e-12)) << "trial " << trial;
    EXPECT_NEAR(r.verification->edges.max_world, longest_edge(r.mesh), 1e-9);
  }
}

TEST(MaxEdge, KeepBackgroundBoundsTheBackgroundToo) {
  const Image3 im = phantom3("ball", 24);
  const auto r = mesh_with(im, 3.0, true, 1.0, false, true);
  ASSERT_TRUE(r.verification);
  EXPECT_TRUE(r.verification->passed()) << failures(*r.verification);
  EXPECT_LE(longest_edge(r.mesh), 3.0 * (1 + 1e-12));
  bool background = false;
  for (auto l : r.mesh.labels) background |= l == 0;
  EXPECT_TRUE(background);
}

TEST(MaxEdge, TwoDimensional) {
  for (const char* name : {"letters", "voronoi2d", "corners2d"}) {
    const Image2 im = phantom2(name, 48);
    for (double s : {1.0, 3.0, 5.0}) {
      const auto r = mesh_with(im, s);
      ASSERT_TRUE(r.verification);
      EXPECT_TRUE(r.verification->passed()) << name << " S=" << s << "\n" << failures(*r.verification);
      EXPECT_LE(longest_edge(r.mesh), s * (1 + 1e-12)) << name << " S=" << s;
    }
  }
}

TEST(MaxEdge, BelowOneVoxelIsRefused) {
  const Image3 im = phantom3("ball", 12);
  MeshOptions o;
  o.max_edge = 0.9;
  auto r = make_mesh(im, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("shorter than one voxel"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("--max-edge 1 or more"), std::string::npos) << r.error();
  Image3 fine = im;
  fine.frame.spacing = {0.25, 0.25, 0.5};
  o.mm = true;
  o.max_edge = 0.2;  // one voxel of the smallest spacing is 0.25 mm
  r = make_mesh(fine, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("--max-edge 0.25 or more"), std::string::npos) << r.error();
  o.max_edge = -1;
  EXPECT_FALSE(make_mesh(fine, o).ok());
}

TEST(MaxEdge, CheckFailsAMeshWithALongerEdge) {
  const Image3 im = phantom3("nested", 24);
  const auto r = mesh_with(im, std::nullopt);
  CheckOptions co;
  co.fidelity = co.topology = false;
  co.max_edge = r.verification->edges.max_voxels;
  EXPECT_TRUE(check_mesh(im, r.mesh, co).passed());
  co.max_edge = r.verification->edges.max_voxels * 0.99;
  const auto bad = check_mesh(im, r.mesh, co);
  ASSERT_FALSE(bad.passed());
  EXPECT_NE(bad.failures[0].find("longest edge"), std::string::npos) << bad.failures[0];
  // In world units: spacing 2 makes every length twice as long in mm.
  Image3 big = im;
  big.frame.spacing = {2, 2, 2};
  Mesh<3> scaled = r.mesh;
  for (auto& p : scaled.points)
    for (auto& x : p) x *= 2;
  co.mm = true;
  co.max_edge = 2 * r.verification->edges.max_voxels;
  EXPECT_TRUE(check_mesh(big, scaled, co).passed());
  co.max_edge = 1.98 * r.verification->edges.max_voxels;
  EXPECT_FALSE(check_mesh(big, scaled, co).passed());
}
