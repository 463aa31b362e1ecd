// `hord check` on reference voxel meshes (everything exact) and on seeded defects.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <numbers>

#include "hord/check.hpp"
#include "hord/phantom.hpp"
#include "hord/iso_grid.hpp"
#include "hord/mesher.hpp"
#include "hord/topology.hpp"
#include "support/mesh_edit.hpp"
#include "support/voxel_mesher.hpp"

using namespace hord;

namespace {

CheckOptions strict(double h = 0.0, double angle = 19.47) {
  CheckOptions o;
  o.angle = angle;
  o.h_im = h;
  o.h_mi = h;
  return o;
}

template <int D>
LabelImage<D> phantom(const std::string& name, int size) {
  auto im = make_phantom(name, size);
  EXPECT_TRUE(im.ok()) << im.error();
  return std::get<LabelImage<D>>(im.value());
}

std::string failures(const CheckReport& r) {
  std::string s;
  for (const auto& f : r.failures) s += f + "\n";
  return s;
}

template <int D>
void expect_exact(const LabelImage<D>& image, const Mesh<D>& mesh, const CheckOptions& opt = strict(), bool kuhn_angles = true) {
  const auto r = check_mesh(image, mesh, opt);
  EXPECT_TRUE(r.passed()) << failures(r);
  EXPECT_TRUE(r.validity.valid());
  EXPECT_TRUE(r.validity.lattice);
  EXPECT_EQ(r.validity.boundary_facets > 0, true);
  EXPECT_TRUE(r.topology_mismatches.empty());
  for (const auto& m : r.fidelity.materials) {
    EXPECT_EQ(m.mesh_to_image.hi, 0.0) << "material " << m.label;
    EXPECT_EQ(m.image_to_mesh.hi, 0.0) << "material " << m.label;
  }
  for (const auto& v : r.validity.volumes) EXPECT_NEAR(v.mesh, v.image, 1e-9 * v.image) << "material " << v.label;
  // Kuhn simplices: dihedral angles 45°, 60°, 90°; right isosceles triangles: 45°, 90°.
  if (!kuhn_angles) return;
  EXPECT_NEAR(r.quality.min_angle, 45.0, 1e-9);
  EXPECT_NEAR(r.quality.max_angle, 90.0, 1e-9);
}

}  // namespace

TEST(CheckVoxelMesh, EveryPhantomIsExact) {
  for (const auto& p : phantom_catalogue()) {
    SCOPED_TRACE(p.name);
    auto im = make_phantom(p.name, p.dim == 3 ? 24 : 40);
    ASSERT_TRUE(im.ok());
    if (p.dim == 3) {
      const auto& image = std::get<Image3>(im.value());
      expect_exact(image, test::voxel_mesh(image));
    } else {
      const auto& image = std::get<Image2>(im.value());
      expect_exact(image, test::voxel_mesh(image));
    }
  }
}

TEST(CheckVoxelMesh, TopologyInvariantsOfKnownShapes) {
  // A solid torus: one component, χ 0; boundary a torus surface (χ 0).
  const auto torus = phantom<3>("torus", 32);
  const auto r = check_mesh(torus, test::voxel_mesh(torus), strict());
  ASSERT_EQ(r.image_topology.materials.size(), 1u);
  EXPECT_EQ(r.image_topology.materials[0].region.euler, std::vector<std::int64_t>{0});
  EXPECT_EQ(r.image_topology.materials[0].boundary.euler, std::vector<std::int64_t>{0});
  // A ball with a cavity holding a ball: material 1 is a shell (χ 2) with two
  // boundary spheres, material 2 a ball.
  const auto cav = phantom<3>("cavity", 32);
  const auto rc = check_mesh(cav, test::voxel_mesh(cav), strict());
  ASSERT_EQ(rc.image_topology.materials.size(), 2u);
  EXPECT_EQ(rc.image_topology.materials[0].region.euler, std::vector<std::int64_t>{2});
  EXPECT_EQ(rc.image_topology.materials[0].boundary.euler, (std::vector<std::int64_t>{2, 2}));
  EXPECT_EQ(rc.image_topology.materials[1].region.euler, std::vector<std::int64_t>{1});
  // 2D disk with a hole: χ 0, boundary two circles (χ 0 each).
  const auto disk = phantom<2>("disk_hole", 48);
  const auto rd = check_mesh(disk, test::voxel_mesh(disk), strict());
  EXPECT_EQ(rd.image_topology.materials[0].region.euler, std::vector<std::int64_t>{0});
  EXPECT_EQ(rd.image_topology.materials[0].boundary.euler, (std::vector<std::int64_t>{0, 0}));
  EXPECT_TRUE(rd.passed()) << failures(rd);
}

TEST(CheckVoxelMesh, PinchesAreReproducedNotSmoothed) {
  // Cubes of one label touching along an edge form one component whose
  // boundary is one pinched complex: the invariants see the pinch.
  Image3 im;
  im.dims = {6, 6, 4};
  im.labels.assign(6 * 6 * 4, 0);
  auto set = [&](int x, int y, int z, Label l) { im.labels[static_cast<std::size_t>(x + 6 * (y + 6 * z))] = l; };
  set(1, 1, 1, 1);
  set(2, 2, 1, 1);  // edge contact
  set(4, 4, 2, 1);
  set(3, 3, 1, 1);  // corner contact with (4,4,2)? (3,3,1)-(4,4,2) share a corner
  const auto r = check_mesh(im, test::voxel_mesh(im), strict());
  EXPECT_TRUE(r.passed()) << failures(r);
  ASSERT_EQ(r.image_topology.materials.size(), 1u);
  EXPECT_EQ(r.image_topology.materials[0].region.components(), 1);
  // Four cubes chained by three pinches: χ = 4 - 3 (edges: χ 1 each... ) — just
  // the mesh must agree with the image, which the pass above asserts.
}

namespace {
template <int D>
void expect_same_invariants(const TopologyInvariants& x, const TopologyInvariants& y, const std::string& what) {
  ASSERT_EQ(x.materials.size(), y.materials.size()) << what;
  for (std::size_t k = 0; k < x.materials.size(); ++k) {
    EXPECT_EQ(x.materials[k].label, y.materials[k].label) << what;
    EXPECT_EQ(x.materials[k].region, y.materials[k].region) << what << " material " << x.materials[k].label;
    EXPECT_EQ(x.materials[k].boundary, y.materials[k].boundary) << what << " material " << x.materials[k].label;
  }
  ASSERT_EQ(x.interfaces.size(), y.interfaces.size()) << what;
  for (std::size_t k = 0; k < x.interfaces.size(); ++k) {
    EXPECT_EQ(x.interfaces[k].a, y.interfaces[k].a) << what;
    EXPECT_EQ(x.interfaces[k].b, y.interfaces[k].b) << what;
    EXPECT_EQ(x.interfaces[k].complex, y.interfaces[k].complex) << what;
  }
}
}  // namespace

TEST(CheckKnownImageTopology, NativeAndIsotropicGridsHaveTheSameInvariants) {
  // Why refinement and check may take the image's invariants on its native
  // voxels: the isotropic grid subdivides each voxel into a box of cells.
  // Random one-voxel labels (pinches everywhere) at integer and non-integer
  // spacing ratios, 3D and 2D.
  std::mt19937 rng(5);
  const std::vector<std::array<double, 3>> spacings{{1, 1, 1.3}, {0.617188, 0.617188, 1.33333}, {1, 2, 3},
                                                    {1.05, 1, 1}, {2.5, 1, 1.7}, {1, 1.5, 1}};
  int compared_2d = 0;
  for (const auto& sp : spacings)
    for (int trial = 0; trial < 4; ++trial) {
      Image3 im;
      const int n = 5 + trial;
      im.dims = {n, n + 1, n - 1};
      im.labels.resize(static_cast<std::size_t>(im.dims[0] * im.dims[1] * im.dims[2]));
      std::uniform_int_distribution<int> pick(0, 1 + trial % 3);
      for (auto& l : im.labels) l = static_cast<Label>(pick(rng));
      im.frame.spacing = sp;
      const IsoGrid<3> iso = make_iso_grid(im);
      ASSERT_FALSE(iso.identity);
      expect_same_invariants<3>(image_topology(iso, 0), image_topology(native_grid(iso), 0), "3D trial");
      Image2 im2;
      im2.dims = {n + 3, n + 2};
      im2.labels.resize(static_cast<std::size_t>(im2.dims[0] * im2.dims[1]));
      for (auto& l : im2.labels) l = static_cast<Label>(pick(rng));
      im2.frame.spacing = {sp[0], sp[2]};
      const IsoGrid<2> iso2 = make_iso_grid(im2);
      if (iso2.identity) continue;  // {1, 1.5, 1} is isotropic in (x, z)
      expect_same_invariants<2>(image_topology(iso2, 0), image_topology(native_grid(iso2), 0), "2D trial");
      ++compared_2d;
    }
  EXPECT_EQ(compared_2d, 20);
}

TEST(CheckKnownImageTopology, UsedForItsBackgroundOnly) {
  // hord mesh hands its refinement's image invariants to the check, which
  // then compares the mesh with them. Tampered invariants
  // show they are used; given for another background they are ignored.
  const auto im = phantom<3>("torus", 20);
  const auto mesh = test::voxel_mesh(im);
  CheckOptions o = strict();
  const auto plain = check_mesh(im, mesh, o);
  ASSERT_TRUE(plain.passed());
  o.image_topology = image_topology(make_iso_grid(im), 0);
  EXPECT_EQ(o.image_topology->materials.size(), plain.image_topology.materials.size());
  const auto known = check_mesh(im, mesh, o);
  EXPECT_TRUE(known.passed());
  EXPECT_TRUE(known.topology_mismatches.empty());
  auto& euler = o.image_topology->materials.at(0).boundary.euler;
  euler.push_back(2);  // one more boundary component
  std::sort(euler.begin(), euler.end());
  EXPECT_FALSE(check_mesh(im, mesh, o).topology_mismatches.empty());
  o.image_topology->background = 7;
  EXPECT_TRUE(check_mesh(im, mesh, o).topology_mismatches.empty());
}

TEST(CheckKnownImageTopology, TheRefinementsInvariantsAreTheNativeImages) {
  // What hord mesh's refinement computed and passed on to its check (the
  // image's invariants, its voxel faces) equals what the check computes
  // itself from the native voxels, for isotropic and anisotropic images.
  int trial = 0;
  for (const char* name : {"linked_tori", "cavity", "pinches", "voronoi"}) {
    auto im = phantom<3>(name, 20);
    if (trial++ % 2) im.frame.spacing = {1.0, 1.0, 1.6};
    MeshOptions mo;
    mo.h_im = mo.h_mi = 1.0;
    const auto r = make_mesh(im, mo);
    ASSERT_TRUE(r.ok()) << r.error();
    ASSERT_TRUE(r->verification.has_value());
    EXPECT_TRUE(r->verification->passed()) << name;
    const TopologyInvariants native = image_topology(native_grid(make_iso_grid(im)), 0);
    ASSERT_EQ(r->verification->image_topology.materials.size(), native.materials.size()) << name;
    for (std::size_t k = 0; k < native.materials.size(); ++k) {
      EXPECT_EQ(r->verification->image_topology.materials[k].region, native.materials[k].region) << name;
      EXPECT_EQ(r->verification->image_topology.materials[k].boundary, native.materials[k].boundary) << name;
    }
    ASSERT_EQ(r->verification->image_topology.interfaces.size(), native.interfaces.size()) << name;
    for (std::size_t k = 0; k < native.interfaces.size(); ++k)
      EXPECT_EQ(r->verification->image_topology.interfaces[k].complex, native.interfaces[k].complex) << name;
    // Fidelity was measured against the native voxel faces the refinement
    // built: the brackets must be those of a check building them.
    CheckOptions co;
    co.h_im = co.h_mi = 1.0;
    const CheckReport own = check_mesh(im, r->mesh, co);
    const auto& a = r->verification->fidelity.materials;
    const auto& b = own.fidelity.materials;
    ASSERT_EQ(a.size(), b.size()) << name;
    ASSERT_FALSE(a.empty()) << name;
    for (std::size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k].label, b[k].label) << name;
      EXPECT_EQ(a[k].mesh_to_image.lo, b[k].mesh_to_image.lo) << name;
      EXPECT_EQ(a[k].mesh_to_image.hi, b[k].mesh_to_image.hi) << name;
      EXPECT_EQ(a[k].image_to_mesh.lo, b[k].image_to_mesh.lo) << name;
      EXPECT_EQ(a[k].image_to_mesh.hi, b[k].image_to_mesh.hi) << name;
    }
  }
}

TEST(CheckDefects, RemovedTetrahedronIsCaught) {
  const auto im = phantom<3>("nested", 24);
  auto mesh = test::voxel_mesh(im);
  const std::size_t c = test::cell_near<3>(mesh, {12.0, 12.0, 12.0}, 3);
  mesh.cells.erase(mesh.cells.begin() + static_cast<std::ptrdiff_t>(c));
  mesh.labels.erase(mesh.labels.begin() + static_cast<std::ptrdiff_t>(c));
  const auto r = check_mesh(im, mesh, strict());
  EXPECT_FALSE(r.passed());
  EXPECT_FALSE(r.topology_mismatches.empty());  // material 3 gains a cavity
  for (const auto& m : r.fidelity.materials) {
    if (m.label == 3) {
      EXPECT_GT(m.mesh_to_image.lo, 0.4);
    }
  }
  for (const auto& v : r.validity.volumes) {
    if (v.label == 3) {
      EXPECT_LT(v.mesh, v.image);
    }
  }
}

TEST(CheckDefects, SwappedLabelIsCaught) {
  const auto im = phantom<3>("nested", 24);
  auto mesh = test::voxel_mesh(im);
  const std::size_t c = test::cell_near<3>(mesh, {12.0, 12.0, 12.0}, 3);
  mesh.labels[c] = 1;
  const auto r = check_mesh(im, mesh, strict());
  EXPECT_FALSE(r.passed());
  EXPECT_FALSE(r.topology_mismatches.empty());
  bool fidelity_failed = false;
  for (const auto& f : r.failures) fidelity_failed |= f.rfind("fidelity", 0) == 0;
  EXPECT_TRUE(fidelity_failed);
}

TEST(CheckDefects, ShiftedMeshHasHausdorffTwo) {
  const auto im = phantom<3>("ball", 24);
  auto mesh = test::voxel_mesh(im);
  for (auto& p : mesh.points) p[0] += 2.0;
  CheckOptions o = strict(1.0);
  const auto r = check_mesh(im, mesh, o);
  ASSERT_EQ(r.fidelity.materials.size(), 1u);
  const auto& m = r.fidelity.materials[0];
  EXPECT_NEAR(m.mesh_to_image.lo, 2.0, 1e-9);
  EXPECT_LE(m.mesh_to_image.hi, 2.0 + o.tolerance);
  EXPECT_NEAR(m.image_to_mesh.lo, 2.0, 1e-9);
  EXPECT_LE(m.image_to_mesh.hi, 2.0 + o.tolerance);
  EXPECT_FALSE(r.passed());
  EXPECT_TRUE(r.topology_mismatches.empty());  // a shift does not change topology
  // With a bound of 2 it passes (within the stated tolerance).
  const auto r2 = check_mesh(im, mesh, strict(2.0));
  EXPECT_TRUE(r2.passed()) << failures(r2);
}

TEST(CheckDefects, FilledTorusHasWrongTopology) {
  const auto torus = phantom<3>("torus", 32);
  // Fill the hole: every voxel within the torus's outer radius and height.
  const auto filled = test::painted(torus, 1, [&](const IVec<3>& i) {
    const double x = (static_cast<double>(i[0]) + 0.5) / 32 - 0.5, y = (static_cast<double>(i[1]) + 0.5) / 32 - 0.5,
                 z = (static_cast<double>(i[2]) + 0.5) / 32 - 0.5;
    return std::hypot(x, y) <= 0.28 && std::abs(z) <= 0.11;
  });
  const auto r = check_mesh(torus, test::voxel_mesh(filled), strict(4.0, 10.0));
  EXPECT_FALSE(r.passed());
  ASSERT_FALSE(r.topology_mismatches.empty());
  EXPECT_NE(r.topology_mismatches[0].find("material 1"), std::string::npos);
}

TEST(CheckDefects, InvertedCellIsCaught) {
  const auto im = phantom<3>("ball", 16);
  auto mesh = test::voxel_mesh(im);
  std::swap(mesh.cells[100][0], mesh.cells[100][1]);
  const auto r = check_mesh(im, mesh, strict());
  EXPECT_EQ(r.validity.inverted, 1);
  EXPECT_FALSE(r.passed());
}

TEST(CheckDefects, OverlappingCellsAreCaught) {
  const auto im = phantom<3>("ball", 16);
  auto mesh = test::voxel_mesh(im);
  // A new tetrahedron with its own vertices, overlapping cells inside the ball.
  const std::size_t c = test::cell_near<3>(mesh, {8.0, 8.0, 8.0});
  const auto base = static_cast<std::int32_t>(mesh.points.size());
  for (auto v : mesh.cells[c]) {
    auto p = mesh.points[static_cast<std::size_t>(v)];
    p[0] += 0.3, p[1] += 0.2, p[2] += 0.1;
    mesh.points.push_back(p);
  }
  mesh.cells.push_back({base, base + 1, base + 2, base + 3});
  mesh.labels.push_back(1);
  const auto r = check_mesh(im, mesh, strict());
  EXPECT_GT(r.validity.cracks, 0);
  EXPECT_FALSE(r.validity.valid());
  EXPECT_FALSE(r.passed());
}

TEST(CheckDefects, DuplicateAndNonConformingCellsAreCaught) {
  const auto im = phantom<3>("ball", 16);
  {
    auto mesh = test::voxel_mesh(im);
    mesh.cells.push_back(mesh.cells[50]);
    mesh.labels.push_back(mesh.labels[50]);
    const auto r = check_mesh(im, mesh, strict());
    EXPECT_EQ(r.validity.duplicate_cells, 1);
    EXPECT_GT(r.validity.nonmanifold_facets, 0);
    EXPECT_FALSE(r.passed());
  }
  {
    // Re-split one voxel with the opposite diagonal (5-tet or other 6-tet
    // split): its faces no longer match the neighbours' -> cracks.
    auto mesh = test::voxel_mesh(im);
    const std::size_t c = test::cell_near<3>(mesh, {8.0, 8.0, 8.0});
    const std::size_t first = c - c % 6;  // the 6 Kuhn tetrahedra of one voxel are consecutive
    Vec<3> lo = mesh.points[static_cast<std::size_t>(mesh.cells[first][0])];
    for (std::size_t k = first; k < first + 6; ++k)
      for (auto v : mesh.cells[k])
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], mesh.points[static_cast<std::size_t>(v)][a]);
    std::array<std::int32_t, 8> corner{};
    for (std::size_t k = first; k < first + 6; ++k)
      for (auto v : mesh.cells[k]) {
        const auto& p = mesh.points[static_cast<std::size_t>(v)];
        int bits = 0;
        for (int a = 0; a < 3; ++a) bits |= (p[a] > lo[a] + 0.5 ? 1 : 0) << a;
        corner[static_cast<std::size_t>(bits)] = v;
      }
    const std::int32_t label = mesh.labels[first];
    mesh.cells.erase(mesh.cells.begin() + static_cast<std::ptrdiff_t>(first), mesh.cells.begin() + static_cast<std::ptrdiff_t>(first + 6));
    mesh.labels.erase(mesh.labels.begin() + static_cast<std::ptrdiff_t>(first), mesh.labels.begin() + static_cast<std::ptrdiff_t>(first + 6));
    // The 5-tetrahedra split: a central tet (1,2,4,7) and four corners.
    const int tets[5][4] = {{1, 2, 4, 7}, {0, 1, 2, 4}, {3, 1, 2, 7}, {5, 1, 4, 7}, {6, 2, 4, 7}};
    for (const auto& t : tets) {
      std::array<std::int32_t, 4> cell{corner[t[0]], corner[t[1]], corner[t[2]], corner[t[3]]};
      const auto& P = mesh.points;
      auto d = [&](int i) { return P[static_cast<std::size_t>(cell[i])]; };
      const auto a = d(0), b = d(1), cc = d(2), e = d(3);
      const double det = (b[0] - a[0]) * ((cc[1] - a[1]) * (e[2] - a[2]) - (cc[2] - a[2]) * (e[1] - a[1])) -
                         (b[1] - a[1]) * ((cc[0] - a[0]) * (e[2] - a[2]) - (cc[2] - a[2]) * (e[0] - a[0])) +
                         (b[2] - a[2]) * ((cc[0] - a[0]) * (e[1] - a[1]) - (cc[1] - a[1]) * (e[0] - a[0]));
      if (det < 0) std::swap(cell[0], cell[1]);
      mesh.cells.push_back(cell);
      mesh.labels.push_back(label);
    }
    const auto r = check_mesh(im, mesh, strict());
    EXPECT_GT(r.validity.cracks, 0);
    EXPECT_FALSE(r.passed());
  }
}

TEST(CheckFrames, AnisotropicAndRotatedImages) {
  auto im = phantom<3>("nested", 20);
  im.frame.spacing = {0.5, 0.5, 1.0};  // integer ratio: the isotropic grid repeats slices
  im.frame.origin = {10.0, -3.0, 7.5};
  const double t = 0.3;
  im.frame.direction = {std::cos(t), -std::sin(t), 0, std::sin(t), std::cos(t), 0, 0, 0, 1};
  const auto mesh = test::voxel_mesh(im);
  CheckOptions resampled = strict(0.0, 10.0);
  resampled.native = false;
  expect_exact(im, mesh, resampled, false);  // isotropic grid, ratio 2: same boundary
  expect_exact(im, mesh, strict(0.0, 10.0), false);  // native (the default): exact too
  CheckOptions native = strict();
  ASSERT_TRUE(native.native);
  const auto rn = check_mesh(im, mesh, native);
  EXPECT_TRUE(rn.passed()) << failures(rn);
  // Non-integer ratio: exact natively; on the isotropic grid within one cell.
  im.frame.spacing = {0.5, 0.5, 0.8};
  const auto mesh2 = test::voxel_mesh(im);
  const auto r2n = check_mesh(im, mesh2, native);
  EXPECT_TRUE(r2n.passed()) << failures(r2n);
  CheckOptions resampled1 = strict(1.0, 10.0);
  resampled1.native = false;
  const auto r2 = check_mesh(im, mesh2, resampled1);
  EXPECT_TRUE(r2.topology_mismatches.empty());
  EXPECT_LE(r2.fidelity.worst_mesh_to_image.hi, 1.0);
  EXPECT_GT(r2.fidelity.worst_mesh_to_image.hi, 0.1);  // the resampling moved the boundary
  // A mirrored frame (det -1): world orientation is still positive.
  im.frame.direction = {1, 0, 0, 0, 1, 0, 0, 0, -1};
  const auto r3 = check_mesh(im, test::voxel_mesh(im), native);
  EXPECT_EQ(r3.validity.inverted, 0);
  EXPECT_TRUE(r3.passed()) << failures(r3);
}

TEST(CheckDeterminism, SameReportForOneAndTwoThreads) {
  const auto im = phantom<3>("voronoi", 20);
  auto mesh = test::voxel_mesh(im);
  for (auto& p : mesh.points) p[1] += 0.37 * std::sin(p[0]);  // off-lattice geometry
  nlohmann::json a, b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    a = to_json(check_mesh(im, mesh, strict()));
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    b = to_json(check_mesh(im, mesh, strict()));
  }
  a.erase("seconds");
  b.erase("seconds");
  EXPECT_EQ(a["fidelity"], b["fidelity"]);
  EXPECT_EQ(a["topology"], b["topology"]);
  EXPECT_EQ(a["quality"], b["quality"]);
  EXPECT_EQ(a["validity"], b["validity"]);  // the volumes too, to the last bit
  EXPECT_EQ(a, b);
}

TEST(CheckFidelity, BracketIsTightOnSlantedMeshes) {
  // A mesh perturbed off the lattice: the bracket [lo, hi] must be narrower
  // than the tolerance, and lo must be a true distance (checked by sampling).
  const auto im = phantom<3>("ball", 16);
  auto mesh = test::voxel_mesh(im);
  for (auto& p : mesh.points) p[2] += 0.25 * std::cos(1.3 * p[0]) * std::sin(0.7 * p[1]);
  CheckOptions o = strict(1.0, 1.0);
  o.tolerance = 0.005;
  const auto r = check_mesh(im, mesh, o);
  for (const auto& m : r.fidelity.materials) {
    EXPECT_LE(m.mesh_to_image.hi - m.mesh_to_image.lo, o.tolerance + 1e-12);
    EXPECT_LE(m.image_to_mesh.hi - m.image_to_mesh.lo, o.tolerance + 1e-12);
    EXPECT_GT(m.mesh_to_image.lo, 0.05);
    EXPECT_LT(m.mesh_to_image.hi, 0.3);
  }
}

namespace {
double point_triangle_distance(const Vec<3>& p, const Vec<3>& a, const Vec<3>& b, const Vec<3>& c) {
  // The nearest of the plane projection (if inside) and the three edges.
  auto sub = [](const Vec<3>& x, const Vec<3>& y) { return Vec<3>{x[0] - y[0], x[1] - y[1], x[2] - y[2]}; };
  auto dot = [](const Vec<3>& x, const Vec<3>& y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
  auto seg = [&](const Vec<3>& x, const Vec<3>& y) {
    const auto d = sub(y, x), w = sub(p, x);
    const double t = std::clamp(dot(w, d) / dot(d, d), 0.0, 1.0);
    const Vec<3> q{x[0] + t * d[0], x[1] + t * d[1], x[2] + t * d[2]};
    const auto e = sub(p, q);
    return std::sqrt(dot(e, e));
  };
  double best = std::min({seg(a, b), seg(b, c), seg(c, a)});
  const auto u = sub(b, a), v = sub(c, a), w = sub(p, a);
  const double uu = dot(u, u), uv = dot(u, v), vv = dot(v, v), wu = dot(w, u), wv = dot(w, v), det = uu * vv - uv * uv;
  if (det > 0) {
    const double s = (vv * wu - uv * wv) / det, t = (uu * wv - uv * wu) / det;
    if (s >= 0 && t >= 0 && s + t <= 1) {
      const Vec<3> q{a[0] + s * u[0] + t * v[0], a[1] + s * u[1] + t * v[1], a[2] + s * u[2] + t * v[2]};
      const auto e = sub(p, q);
      best = std::min(best, std::sqrt(dot(e, e)));
    }
  }
  return best;
}
}  // namespace

TEST(CheckFidelity, ImageToMeshBracketHoldsTheSampledMaximumOverFaceBlocks) {
  // The sources of h(I,M) are aligned blocks of 2 x 2 voxel faces where the
  // material has them (one piece each). On a box whose voxel mesh is bent
  // unevenly, every sampled point of every voxel face of the box lies within
  // the reported hi of the mesh boundary (brute force over the boundary
  // triangles), and lo is at most the largest sampled distance plus the
  // sampling's reach: a block that covered fewer faces than it stands for
  // would report a smaller hi than a face's points reach.
  LabelImage<3> im;
  im.dims = {14, 14, 14};
  im.labels.assign(14 * 14 * 14, 0);
  for (int z = 3; z < 11; ++z)
    for (int y = 3; y < 11; ++y)
      for (int x = 3; x < 11; ++x) im.labels[static_cast<std::size_t>(x + 14 * (y + 14 * z))] = 1;
  auto mesh = test::voxel_mesh(im);
  // A bump above the voxel (7, 7) of the faces normal to z: the farthest
  // face points are in the face of that voxel, the last of its block.
  for (auto& p : mesh.points) p[2] += 0.6 * std::exp(-((p[0] - 7) * (p[0] - 7) + (p[1] - 7) * (p[1] - 7)) / 1.5);
  CheckOptions o = strict(1.0, 1.0);
  o.tolerance = 0.005;
  const auto r = check_mesh(im, mesh, o);
  ASSERT_EQ(r.fidelity.materials.size(), 1u);
  const auto& m = r.fidelity.materials[0];
  // The mesh's boundary triangles: faces of one cell only.
  std::map<std::array<std::int32_t, 3>, int> count;
  for (const auto& c : mesh.cells)
    for (int k = 0; k < 4; ++k) {
      std::array<std::int32_t, 3> f{};
      for (int j = 0, n = 0; j < 4; ++j)
        if (j != k) f[static_cast<std::size_t>(n++)] = c[static_cast<std::size_t>(j)];
      std::sort(f.begin(), f.end());
      ++count[f];
    }
  std::vector<std::array<std::int32_t, 3>> boundary;
  for (const auto& [f, n] : count)
    if (n == 1) boundary.push_back(f);
  ASSERT_FALSE(boundary.empty());
  // Voxel faces of the box in world coordinates (voxel i spans i +- 1/2), 5 x 5 samples each.
  double sampled = 0;
  for (int a = 0; a < 3; ++a)
    for (double plane : {2.5, 10.5})
      for (int i = 3; i < 11; ++i)
        for (int j = 3; j < 11; ++j)
          for (int u = 0; u <= 4; ++u)
            for (int v = 0; v <= 4; ++v) {
              Vec<3> q{};
              q[static_cast<std::size_t>(a)] = plane;
              q[static_cast<std::size_t>((a + 1) % 3)] = i - 0.5 + u / 4.0;
              q[static_cast<std::size_t>((a + 2) % 3)] = j - 0.5 + v / 4.0;
              double d = 1e300;
              for (const auto& t : boundary)
                d = std::min(d, point_triangle_distance(q, mesh.points[static_cast<std::size_t>(t[0])], mesh.points[static_cast<std::size_t>(t[1])],
                                                        mesh.points[static_cast<std::size_t>(t[2])]));
              sampled = std::max(sampled, d);
            }
  EXPECT_GT(sampled, 0.2);
  EXPECT_LE(sampled, m.image_to_mesh.hi + 1e-9);
  EXPECT_LE(m.image_to_mesh.hi - m.image_to_mesh.lo, o.tolerance + 1e-12);
  EXPECT_LE(m.image_to_mesh.lo, sampled + 0.18);  // every point is within 0.18 of a sample; the distance is 1-Lipschitz
}

// The image's region components, built in parallel slabs along z and joined
// across slab boundaries, against a breadth-first search over closed voxels
// (26-neighbours); random sparse labels make many components that cross the
// slabs (one or two layers each here) and touch only at edges and corners.
TEST(ImageTopology, RegionComponentsMatchBreadthFirstSearchAndDoNotDependOnThreads) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 6; ++trial) {
    Image3 im;
    im.dims = {13 + trial, 11, 40 + 3 * trial};
    const std::int64_t n = static_cast<std::int64_t>(im.dims[0]) * im.dims[1] * im.dims[2];
    im.labels.resize(static_cast<std::size_t>(n));
    std::uniform_int_distribution<int> pick(0, 9);
    for (auto& l : im.labels) {
      const int x = pick(rng);
      l = static_cast<Label>(x < 6 ? 0 : x - 5);  // background 60 %, labels 1..4
    }
    std::map<Label, std::int64_t> expected;  // components per label, by BFS
    std::vector<char> seen(static_cast<std::size_t>(n), 0);
    auto at = [&](int x, int y, int z) { return im.labels[static_cast<std::size_t>(x + im.dims[0] * (y + im.dims[1] * static_cast<std::int64_t>(z)))]; };
    for (int z = 0; z < im.dims[2]; ++z)
      for (int y = 0; y < im.dims[1]; ++y)
        for (int x = 0; x < im.dims[0]; ++x) {
          const std::size_t k = static_cast<std::size_t>(x + im.dims[0] * (y + im.dims[1] * static_cast<std::int64_t>(z)));
          const Label l = im.labels[k];
          if (l == 0 || seen[k]) continue;
          ++expected[l];
          std::vector<std::array<int, 3>> queue{{x, y, z}};
          seen[k] = 1;
          while (!queue.empty()) {
            const auto p = queue.back();
            queue.pop_back();
            for (int dz = -1; dz <= 1; ++dz)
              for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                  const int qx = p[0] + dx, qy = p[1] + dy, qz = p[2] + dz;
                  if (qx < 0 || qy < 0 || qz < 0 || qx >= im.dims[0] || qy >= im.dims[1] || qz >= im.dims[2]) continue;
                  const std::size_t q = static_cast<std::size_t>(qx + im.dims[0] * (qy + im.dims[1] * static_cast<std::int64_t>(qz)));
                  if (seen[q] || at(qx, qy, qz) != l) continue;
                  seen[q] = 1;
                  queue.push_back({qx, qy, qz});
                }
          }
        }
    const IsoGrid<3> grid = make_iso_grid(im);
    TopologyInvariants one, two;
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
      one = image_topology(grid, 0);
    }
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
      two = image_topology(grid, 0);
    }
    ASSERT_EQ(one.materials.size(), expected.size());
    for (const auto& m : one.materials) EXPECT_EQ(m.region.components(), expected[static_cast<Label>(m.label)]) << "trial " << trial << " label " << m.label;
    EXPECT_TRUE(compare_topology(one, two).empty());
    for (std::size_t i = 0; i < one.materials.size(); ++i) {
      EXPECT_EQ(one.materials[i].region, two.materials[i].region);
      EXPECT_EQ(one.materials[i].boundary, two.materials[i].boundary);
    }
  }
}
