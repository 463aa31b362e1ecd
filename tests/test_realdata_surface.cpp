// The octree surface on real segmentations: watertight, within both bounds per
// material, interface and boundary topology equal to the image's. Full aal and
// liver at H = 4 (H = 2 is covered by the full meshing tests, whose boundary
// is this surface), crops of both for H = 0, 1, 2, 4.
#include <gtest/gtest.h>

#include "hord/image_io.hpp"
#include "hord/surface.hpp"
#include "support/crop.hpp"
#include "support/paths.hpp"
#include "support/surface_checks.hpp"
#include "surface/fidelity_feasibility.hpp"
#include "hord/iso_grid.hpp"

using namespace hord;

namespace {
void expect_good(const Image3& im, double h, const std::string& what) { test::expect_surface_good(im, h, what, true); }
}  // namespace

TEST(RealDataSurface, AalAndLiverFullAtH4) {
  HORD_REQUIRE_FILE(test::kAal);
  HORD_REQUIRE_FILE(test::kLiver);
  for (const auto& path : {test::kAal, test::kLiver}) {
    auto im = read_label_image_3d(path);
    ASSERT_TRUE(im.ok()) << im.error();
    expect_good(*im, 4.0, path);
  }
}

TEST(RealDataSurface, CropsAllBounds) {
  HORD_REQUIRE_FILE(test::kAal);
  HORD_REQUIRE_FILE(test::kLiver);
  auto aal = read_label_image_3d(test::kAal);
  auto liver = read_label_image_3d(test::kLiver);
  ASSERT_TRUE(aal.ok() && liver.ok());
  const Image3 a = test::crop(*aal, {60, 80, 50}, {48, 48, 48});
  const Image3 l = test::crop_around(*liver, 84, 24);
  // The liver's spacing ratio is 2.16: its exact native boundary (H = 0) is
  // off the lattice; the smallest guaranteed bound replaces it.
  const double hs = surface::smallest_guaranteed_bound(make_iso_grid(l));
  for (double h : {0.0, 1.0, 2.0, 4.0}) {
    expect_good(a, h, "aal crop");
    expect_good(l, h == 0.0 ? hs : h, "liver crop");
  }
}
