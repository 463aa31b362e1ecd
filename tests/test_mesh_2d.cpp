// Two-dimensional HORD: the stencil theorem (every fill triangle has angles of
// at least 45°), and hord mesh on the 2D phantoms and on random label images,
// judged by hord check (validity, angles, two-sided Hausdorff per material,
// topology), decimated and not, plus determinism across thread counts.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <random>

#include "fill/fill_2d.hpp"
#include "geometry/predicates.hpp"
#include "hord/iso_grid.hpp"
#include "hord/mesher.hpp"
#include "hord/phantom.hpp"
#include "support/mesh_guarantees.hpp"
#include "surface/refine_2d.hpp"

using namespace hord;

namespace {
using geom::i128;
using P2 = std::array<std::int64_t, 2>;

// Exactly: is every angle of triangle (a, b, c) >= 45°? cos(angle) <= 1/sqrt(2)
// iff the dot product is <= 0 or 2 dot^2 <= |u|^2 |w|^2. `equal` counts angles
// of exactly 45°.
bool angles_at_least_45(const P2& a, const P2& b, const P2& c, int* equal) {
  const P2 v[3] = {a, b, c};
  for (int k = 0; k < 3; ++k) {
    const P2& o = v[k];
    const P2& x = v[(k + 1) % 3];
    const P2& y = v[(k + 2) % 3];
    const i128 ux = x[0] - o[0], uy = x[1] - o[1], wx = y[0] - o[0], wy = y[1] - o[1];
    const i128 d = ux * wx + uy * wy;
    if (d <= 0) continue;
    const i128 lhs = 2 * d * d, rhs = (ux * ux + uy * uy) * (wx * wx + wy * wy);
    if (lhs > rhs) return false;
    if (lhs == rhs) ++*equal;
  }
  return true;
}

std::string failures(const CheckReport& r) {
  std::string s;
  for (std::size_t i = 0; i < r.failures.size() && i < 12; ++i) s += r.failures[i] + "\n";
  return s;
}

Image2 phantom2(const std::string& name, int size = 0) {
  auto p = make_phantom(name, size);
  EXPECT_TRUE(p.ok()) << p.error();
  return std::get<Image2>(p.value());
}

// Random 2D label images: a few Voronoi blobs plus isolated specks, so that
// pinches, one-pixel regions and junctions all occur.
Image2 random_image(unsigned seed, int n, int labels) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pos(0, n - 1), lab(0, labels);
  Image2 im;
  im.dims = {n, n};
  im.labels.resize(static_cast<std::size_t>(n * n));
  std::vector<std::array<int, 3>> sites;
  for (int k = 0; k < 6; ++k) sites.push_back({pos(rng), pos(rng), lab(rng)});
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      int best = 0;
      long bd = 1L << 40;
      for (int k = 0; k < static_cast<int>(sites.size()); ++k) {
        const long d = long(x - sites[k][0]) * (x - sites[k][0]) + long(y - sites[k][1]) * (y - sites[k][1]);
        if (d < bd) bd = d, best = k;
      }
      im.labels[static_cast<std::size_t>(y * n + x)] = static_cast<Label>(sites[static_cast<std::size_t>(best)][2]);
    }
  for (int k = 0; k < 8; ++k) im.labels[static_cast<std::size_t>(pos(rng) * n + pos(rng))] = static_cast<Label>(lab(rng));
  return im;
}
}  // namespace

// The 2D stencils: a leaf's cycle has its corners and, on each side, its
// midpoint or not (a side split by smaller neighbours has the midpoint as
// their common corner and no other point: the quarter points are never
// used). Every fan triangle from the centre is right isosceles.
TEST(Fill2D, StencilEnumerationProves45Degrees) {
  int equal = 0, triangles = 0;
  for (int mask = 0; mask < 16; ++mask) {
    std::vector<P2> ring;
    const P2 corners[4] = {{0, 0}, {4, 0}, {4, 4}, {0, 4}};
    for (int s = 0; s < 4; ++s) {
      ring.push_back(corners[s]);
      if (mask >> s & 1) ring.push_back({(corners[s][0] + corners[(s + 1) % 4][0]) / 2, (corners[s][1] + corners[(s + 1) % 4][1]) / 2});
    }
    for (std::size_t k = 0; k < ring.size(); ++k) {
      ++triangles;
      const P2 c{2, 2};
      EXPECT_GT(geom::orient2d({c[0], c[1]}, {ring[k][0], ring[k][1]}, {ring[(k + 1) % ring.size()][0], ring[(k + 1) % ring.size()][1]}), 0);
      EXPECT_TRUE(angles_at_least_45(c, ring[k], ring[(k + 1) % ring.size()], &equal));
    }
  }
  EXPECT_GT(equal, 0);  // the bound is attained
  EXPECT_EQ(triangles, 16 * 4 + 32);
  EXPECT_EQ(kFillAngleBound2D, 45.0);  // the bound --angle accepts is the one enumerated here
}

// The fill of real quadtrees only ever produces those stencils: every triangle
// of every fill of many random images is counter-clockwise with angles >= 45°,
// checked exactly on the lattice.
TEST(Fill2D, RealQuadtreesUseOnlyTheStencils) {
  for (unsigned seed = 1; seed <= 25; ++seed) {
    const Image2 im = random_image(seed, 40, 3);
    const IsoGrid<2> iso = make_iso_grid(im);
    surface::RefineOptions ro;
    ro.h_im = ro.h_mi = static_cast<double>(seed % 3);
    const auto rf = surface::refine_2d(iso, ro);
    const auto lt = fill::fill_quadtree(rf.tree, rf.analysis, 0, true);
    ASSERT_FALSE(lt.tris.empty());
    for (const auto& t : lt.tris) {
      const auto& a = lt.points[static_cast<std::size_t>(t[0])];
      const auto& b = lt.points[static_cast<std::size_t>(t[1])];
      const auto& c = lt.points[static_cast<std::size_t>(t[2])];
      int eq = 0;
      ASSERT_GT(geom::orient2d({a[0], a[1]}, {b[0], b[1]}, {c[0], c[1]}), 0) << "seed " << seed;
      ASSERT_TRUE(angles_at_least_45({a[0], a[1]}, {b[0], b[1]}, {c[0], c[1]}, &eq)) << "seed " << seed;
    }
  }
}

TEST(Mesh2D, AboveTheStencilBoundIsRefused) {
  MeshOptions o;
  o.angle = 45.5;
  auto r = make_mesh(phantom2("disk_hole"), o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("45"), std::string::npos) << r.error();
}

TEST(Mesh2D, PhantomsAllBoundsAndAngles) {
  for (const char* name : {"disk_hole", "brain", "letters", "voronoi2d", "corners2d"}) {
    const Image2 im = phantom2(name);
    for (double h : {0.0, 1.0, 2.0}) {
      test::expect_mesh_guarantees(im, h, 19.47, false, name);
      for (double a : {10.0, 19.47, 30.0, 45.0}) test::expect_mesh_guarantees(im, h, a, true, name);
    }
  }
}

// The paper's Fig. 2 setting: 128x128 brain slice with a tumour, 19.47°, H = 2.
TEST(Mesh2D, BrainSliceAtThePapersSettingDecimates) {
  MeshOptions o;
  o.angle = 19.47;
  o.h_im = o.h_mi = 2.0;
  auto r = make_mesh(phantom2("brain"), o);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_TRUE(r->verification->passed()) << failures(*r->verification);
  EXPECT_LE(4 * static_cast<std::int64_t>(r->mesh.cells.size()), r->filled_cells)
      << r->mesh.cells.size() << " of " << r->filled_cells;
}

TEST(Mesh2D, RandomImagesPropertyTest) {
  for (unsigned seed = 100; seed < 130; ++seed) {
    const Image2 im = random_image(seed, 28, 2 + static_cast<int>(seed % 3));
    const double h = static_cast<double>(seed % 3);
    const std::string what = "random seed " + std::to_string(seed);
    test::expect_mesh_guarantees(im, h, 19.47, false, what);
    test::expect_mesh_guarantees(im, h, 19.47, true, what);
    test::expect_mesh_guarantees(im, h, 30.0, true, what);
  }
}

// Anisotropic pixels and a mirrored frame: guarantees hold on the isotropic
// lattice, the mesh overlays the image in world coordinates, cells stay
// counter-clockwise in the world.
TEST(Mesh2D, AnisotropicMirroredFrame) {
  Image2 im = phantom2("brain", 64);
  im.frame.spacing = {0.5, 1.25};
  im.frame.origin = {10.0, -3.0};
  im.frame.direction = {-1.0, 0.0, 0.0, 1.0};
  test::expect_mesh_guarantees(im, 1.0, 19.47, true, "anisotropic brain");
}

TEST(Mesh2D, SameMeshForOneAndTwoThreads) {
  const Image2 im = phantom2("voronoi2d");
  MeshOptions o;
  o.angle = 19.47;
  o.h_im = o.h_mi = 1.0;
  o.verify = false;
  Result<MeshResult2> r1 = Error{""}, r2 = Error{""};
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    r1 = make_mesh(im, o);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    r2 = make_mesh(im, o);
  }
  ASSERT_TRUE(r1.ok() && r2.ok());
  EXPECT_EQ(r1->mesh.points, r2->mesh.points);
  EXPECT_EQ(r1->mesh.cells, r2->mesh.cells);
  EXPECT_EQ(r1->mesh.labels, r2->mesh.labels);
}
