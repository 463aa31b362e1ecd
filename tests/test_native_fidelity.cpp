// Fidelity against the user's own voxels (issue 13): on anisotropic images
// whose spacing ratios are not integers the native voxel planes are not on the
// isotropic lattice; hord mesh must still meet both bounds against them, and
// refuse, with the smallest bound it guarantees, bounds it cannot meet.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>

#include "check/fidelity_reference.hpp"
#include "hord/check.hpp"
#include "hord/iso_grid.hpp"
#include "hord/mesher.hpp"
#include "hord/phantom.hpp"
#include "support/mesh_guarantees.hpp"
#include "support/voxel_mesher.hpp"
#include "surface/fidelity_feasibility.hpp"

using namespace hord;

namespace {

template <int D>
LabelImage<D> phantom(const std::string& name, int size) {
  auto im = make_phantom(name, size);
  EXPECT_TRUE(im.ok()) << im.error();
  return std::get<LabelImage<D>>(im.value());
}

Image3 with_spacing(Image3 im, Vec<3> spacing) {
  im.frame.spacing = spacing;
  return im;
}

std::string failures(const CheckReport& r) {
  std::string s;
  for (const auto& f : r.failures) s += f + "\n";
  return s;
}

}  // namespace

TEST(NativeRatio, IntegersWithinRoundingAreIntegers) {
  EXPECT_EQ(native_ratio(0.3, 0.1), 3.0);  // 2.9999999999999996 in doubles
  EXPECT_EQ(native_ratio(2.0, 1.0), 2.0);
  EXPECT_DOUBLE_EQ(native_ratio(2.16, 1.0), 2.16);
  EXPECT_DOUBLE_EQ(native_ratio(1.3, 0.7), 1.3 / 0.7);
}

TEST(LatticeOffsets, ExactForIntegerRatiosAndBelowHalfOtherwise) {
  auto im = phantom<3>("nested", 12);
  im.frame.spacing = {1.0, 1.0, 2.0};
  {
    const auto iso = make_iso_grid(im);
    const auto e = detail::lattice_offsets(iso);
    EXPECT_EQ(e[0], 0.0);
    EXPECT_EQ(e[1], 0.0);
    EXPECT_EQ(e[2], 0.0);
    EXPECT_EQ(detail::resampling_distance(iso, 0), 0.0);
    EXPECT_EQ(surface::smallest_guaranteed_bound(iso), 0.0);
  }
  im.frame.spacing = {1.0, 1.0, 2.16};
  const auto iso = make_iso_grid(im);
  const auto e = detail::lattice_offsets(iso);
  EXPECT_EQ(e[0], 0.0);
  EXPECT_EQ(e[1], 0.0);
  // By hand: plane k at 2.16 k lands on the count of cells j with floor((j+½)/2.16) < k.
  double worst = 0;
  for (int k = 0; k <= 12; ++k) {
    int j = 0;
    if (k == 12) {
      j = static_cast<int>(std::llround(12 * 2.16));
    } else {
      while (std::floor((j + 0.5) / 2.16) < k) ++j;
    }
    worst = std::max(worst, std::abs(j - 2.16 * k));
  }
  EXPECT_NEAR(e[2], worst, 1e-12);
  EXPECT_GT(e[2], 0.0);
  EXPECT_LE(e[2], 0.5);
  // The isotropic voxel surface is within the offset of the native one.
  const double d0 = detail::resampling_distance(iso, 0);
  EXPECT_GT(d0, 0.0);
  EXPECT_LE(d0, detail::lattice_offset_bound(iso) + 1e-3);
  EXPECT_GE(surface::smallest_guaranteed_bound(iso), detail::lattice_offset_bound(iso));
}

TEST(CertifyLimit, BelowThePositiveBoundsAndExactAtZero) {
  EXPECT_EQ(detail::certify_limit(0.0), 0.0);
  for (double h : {0.5, 1.0, 2.0, 100.0}) {
    EXPECT_LT(detail::certify_limit(h), h);
    EXPECT_GT(detail::certify_limit(h), h - 1e-6);
  }
}

// The images of the issue: 1 x 1 x 2.16, 0.7 x 1.3 x 1, and a rotated frame.
std::vector<std::pair<std::string, Image3>> anisotropic_images() {
  std::vector<std::pair<std::string, Image3>> out;
  out.emplace_back("nested 1x1x2.16", with_spacing(phantom<3>("nested", 14), {1.0, 1.0, 2.16}));
  out.emplace_back("voronoi 0.7x1.3x1", with_spacing(phantom<3>("voronoi", 12), {0.7, 1.3, 1.0}));
  Image3 r = with_spacing(phantom<3>("torus", 14), {1.0, 1.37, 0.8});
  const double t = 0.4;
  r.frame.direction = {std::cos(t), 0, std::sin(t), 0, 1, 0, -std::sin(t), 0, std::cos(t)};
  r.frame.origin = {-3.0, 12.5, 4.0};
  out.emplace_back("torus 1x1.37x0.8 rotated", r);
  return out;
}

TEST(NativeFidelity, MeshesPassAgainstTheNativeVoxels) {
  for (const auto& [what, im] : anisotropic_images())
    for (double h : {1.0, 2.0}) {
      test::expect_mesh_guarantees(im, h, 15.0, false, what);
      test::expect_mesh_guarantees(im, h, 15.0, true, what);
      // And an independent hord check, native being its default.
      MeshOptions o;
      o.h_im = o.h_mi = h;
      o.verify = false;
      auto r = make_mesh(im, o);
      ASSERT_TRUE(r.ok()) << r.error();
      CheckOptions c;
      c.angle = 15.0;
      c.h_im = c.h_mi = h;
      ASSERT_TRUE(c.native);
      const auto rep = check_mesh(im, r->mesh, c);
      EXPECT_TRUE(rep.passed()) << what << " H=" << h << "\n" << failures(rep);
      EXPECT_NE(rep.reference.find("native"), std::string::npos) << rep.reference;
    }
}

TEST(NativeFidelity, ZeroOnANonIntegerGridIsRefusedWithTheSmallestBound) {
  for (const auto& [what, im] : anisotropic_images()) {
    MeshOptions o;
    o.h_im = o.h_mi = 0.0;
    auto r = make_mesh(im, o);
    ASSERT_FALSE(r.ok()) << what << ": H=0 cannot be exact on the lattice";
    EXPECT_NE(r.error().find("cannot be met against the native voxels"), std::string::npos) << r.error();
    // The suggested bound works.
    const auto iso = make_iso_grid(im);
    const double hs = surface::smallest_guaranteed_bound(iso);
    EXPECT_NE(r.error().find(fmt::format("--hausdorff {:g}", hs)), std::string::npos) << r.error();
    test::expect_mesh_guarantees(im, hs, 15.0, true, what + " at the suggested bound");
  }
}

TEST(NativeFidelity, ZeroOnIntegerRatiosIsTheExactVoxelBoundary) {
  auto im = with_spacing(phantom<3>("nested", 12), {0.5, 0.5, 1.5});
  test::expect_mesh_guarantees(im, 0.0, 15.0, false, "nested 0.5x0.5x1.5");
  test::expect_mesh_guarantees(im, 0.0, 15.0, true, "nested 0.5x0.5x1.5");
}

TEST(NativeFidelity, TwoDimensionalNonIntegerRatios) {
  auto im = phantom<2>("disk_hole", 32);
  im.frame.spacing = {1.0, 1.7};
  for (double h : {1.0, 2.0}) test::expect_mesh_guarantees(im, h, 20.0, true, "disk_hole 1x1.7");
  MeshOptions o;
  o.h_im = o.h_mi = 0.0;
  auto r = make_mesh(im, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("cannot be met"), std::string::npos) << r.error();
}

TEST(NativeFidelity, TheTwoReferencesOfHordCheck) {
  // A mesh of the native voxel cubes is exact against the native voxels (the
  // default) and off by at most the lattice offset against the resampling.
  const auto im = with_spacing(phantom<3>("nested", 14), {1.0, 1.0, 2.16});
  const auto mesh = test::voxel_mesh(im);
  CheckOptions nat, res;
  res.native = false;
  const auto a = check_mesh(im, mesh, nat), b = check_mesh(im, mesh, res);
  // (Off the 1/1024 lattice: exact up to rounding and the bracket width.)
  EXPECT_LE(a.fidelity.worst_mesh_to_image.hi, nat.tolerance);
  EXPECT_LE(a.fidelity.worst_image_to_mesh.hi, nat.tolerance);
  const double e = detail::lattice_offset_bound(make_iso_grid(im));
  EXPECT_GT(b.fidelity.worst_mesh_to_image.hi, 2 * res.tolerance);
  EXPECT_LE(b.fidelity.worst_mesh_to_image.hi, e + res.tolerance);
  EXPECT_LE(b.fidelity.worst_image_to_mesh.hi, e + res.tolerance);
  EXPECT_TRUE(a.topology_mismatches.empty());
  EXPECT_TRUE(b.topology_mismatches.empty());
}
