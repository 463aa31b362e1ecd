// hord mesh on real segmentations: the aal atlas (116 labels, pinches) and
// CGAL's liver (anisotropic, noisy, a 2-voxel label). Full images at one
// setting (the benchmark runs the whole matrix, see bench/run_benchmark.sh);
// crops holding many labels for the other bounds and angles.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "hord/image_io.hpp"
#include "hord/iso_grid.hpp"
#include "hord/mesher.hpp"
#include "support/crop.hpp"
#include "support/mesh_guarantees.hpp"
#include "support/paths.hpp"
#include "surface/fidelity_feasibility.hpp"

using namespace hord;

using test::expect_mesh_guarantees;

// RealDataMesh.AalFull is in test_realdata_facet_tags.cpp: the same mesh of
// full aal also has its facet tags counted there.

TEST(RealDataMesh, LiverFull) {
  HORD_REQUIRE_FILE(test::kLiver);
  auto im = read_label_image_3d(test::kLiver);
  ASSERT_TRUE(im.ok()) << im.error();
  expect_mesh_guarantees(*im, 2.0, 15.0, true, "liver", 0.25);
}

TEST(RealDataMesh, AalCropMatrix) {
  HORD_REQUIRE_FILE(test::kAal);
  auto im = read_label_image_3d(test::kAal);
  ASSERT_TRUE(im.ok());
  // A 40^3 box through the middle of the brain: dozens of labels, junctions, pinches.
  const Image3 c = test::crop(*im, {70, 90, 60}, {40, 40, 40});
  for (double h : {0.0, 1.0, 2.0}) {
    expect_mesh_guarantees(c, h, 15.0, false, "aal crop (fill)");
    for (double a : {10.0, 15.0, 19.47}) expect_mesh_guarantees(c, h, a, true, "aal crop");
  }
}

TEST(RealDataMesh, LiverCropMatrix) {
  HORD_REQUIRE_FILE(test::kLiver);
  auto im = read_label_image_3d(test::kLiver);
  ASSERT_TRUE(im.ok());
  // The box around the 2-voxel label 84 and its neighbours.
  const Image3 c = test::crop_around(*im, 84, 20);
  // Spacing ratio 2.16: H = 0 (the exact native boundary) is off the lattice
  // and refused; the smallest guaranteed bound is met instead.
  MeshOptions exact;
  exact.h_im = exact.h_mi = 0.0;
  auto r0 = make_mesh(c, exact);
  ASSERT_FALSE(r0.ok());
  EXPECT_NE(r0.error().find("cannot be met against the native voxels"), std::string::npos) << r0.error();
  const double hs = surface::smallest_guaranteed_bound(make_iso_grid(c));
  EXPECT_GT(hs, 0.0);
  EXPECT_LE(hs, 1.0);
  for (double h : {hs, 1.0, 2.0}) {
    expect_mesh_guarantees(c, h, 15.0, false, "liver crop (fill)");
    for (double a : {10.0, 15.0, 19.47}) expect_mesh_guarantees(c, h, a, true, "liver crop");
  }
}

TEST(RealDataMesh, CropsIdenticalForOneAndTwoThreads) {
  HORD_REQUIRE_FILE(test::kAal);
  HORD_REQUIRE_FILE(test::kLiver);
  auto aal = read_label_image_3d(test::kAal);
  auto liver = read_label_image_3d(test::kLiver);
  ASSERT_TRUE(aal.ok() && liver.ok());
  const std::vector<std::pair<std::string, Image3>> crops = {{"aal", test::crop(*aal, {70, 90, 60}, {40, 40, 40})},
                                                              {"liver", test::crop_around(*liver, 84, 20)}};
  for (const auto& [what, im] : crops) {
    MeshOptions o;
    o.h_im = o.h_mi = 2.0;
    o.angle = 15.0;
    o.decimate_block = 16;  // several blocks even on a crop
    std::array<MeshResult, 2> r;
    for (int threads : {1, 2}) {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
      auto m = make_mesh(im, o);
      ASSERT_TRUE(m.ok()) << m.error();
      r[static_cast<std::size_t>(threads - 1)] = std::move(*m);
    }
    EXPECT_TRUE(r[0].verification->passed()) << what;
    EXPECT_EQ(r[0].mesh.points, r[1].mesh.points) << what;
    EXPECT_EQ(r[0].mesh.cells, r[1].mesh.cells) << what;
    EXPECT_EQ(r[0].mesh.labels, r[1].mesh.labels) << what;
  }
}
