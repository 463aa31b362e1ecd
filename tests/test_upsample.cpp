// test::upsample and `hord_testtool crop --upsample K` (the scale row of
// bench/run_benchmark.sh): each voxel becomes K^3 voxels of its label that
// tile its cube, so the image box and every label's region keep their world
// position.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hord/image_io.hpp"
#include "support/paths.hpp"
#include "support/run.hpp"
#include "support/upsample.hpp"

using namespace hord;

namespace {

// A random 3-label image with anisotropic spacing, an off-axis origin and a
// rotated (non-permutation) direction.
Image3 random_image(IVec<3> dims, unsigned seed) {
  Image3 im;
  im.dims = dims;
  im.frame.origin = {-12.5, 3.25, 40.0};
  im.frame.spacing = {0.7, 1.3, 2.16};
  const double c = std::cos(0.3), s = std::sin(0.3);
  im.frame.direction = {c, -s, 0, s, c, 0, 0, 0, 1};  // rotation about world z
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> label(0, 2);
  im.labels.resize(static_cast<std::size_t>(im.size()));
  for (auto& l : im.labels) l = static_cast<Label>(label(rng));
  return im;
}

Vec<3> world(const Image3& im, double x, double y, double z) { return im.frame.to_world({x, y, z}); }

double dist(const Vec<3>& a, const Vec<3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

}  // namespace

TEST(Upsample, EveryNewVoxelLiesInsideTheOldVoxelWhoseLabelItCarries) {
  const Image3 im = random_image({5, 4, 3}, 7);
  for (int k : {2, 3}) {
    const Image3 up = test::upsample(im, k);
    ASSERT_EQ(up.dims, (IVec<3>{5 * k, 4 * k, 3 * k}));
    ASSERT_EQ(up.labels.size(), static_cast<std::size_t>(up.size()));
    for (int a = 0; a < 3; ++a) EXPECT_DOUBLE_EQ(up.frame.spacing[a], im.frame.spacing[a] / k);
    EXPECT_EQ(up.frame.direction, im.frame.direction);
    IVec<3> j{};
    for (j[2] = 0; j[2] < up.dims[2]; ++j[2])
      for (j[1] = 0; j[1] < up.dims[1]; ++j[1])
        for (j[0] = 0; j[0] < up.dims[0]; ++j[0]) {
          // The new voxel's centre, in the old image's continuous index.
          const Vec<3> p = im.frame.to_index(up.frame.to_world({double(j[0]), double(j[1]), double(j[2])}));
          IVec<3> i{};
          for (int a = 0; a < 3; ++a) {
            i[a] = static_cast<std::int64_t>(std::lround(p[a]));
            // Strictly inside the old voxel's cube: at least half a new voxel from its faces.
            EXPECT_LE(std::abs(p[a] - static_cast<double>(i[a])), 0.5 - 0.5 / k + 1e-9) << "k " << k << " axis " << a;
            EXPECT_EQ(i[a], j[a] / k);
          }
          ASSERT_EQ(up.at(j), im.at(i)) << "k " << k;
        }
  }
}

TEST(Upsample, KeepsTheImageBoxInTheWorld) {
  const Image3 im = random_image({6, 5, 4}, 3);
  const Image3 up = test::upsample(im, 2);
  // Opposite corners of the box (voxel cubes span index +- 1/2).
  EXPECT_LT(dist(world(up, -0.5, -0.5, -0.5), world(im, -0.5, -0.5, -0.5)), 1e-9);
  EXPECT_LT(dist(world(up, 11.5, 9.5, 7.5), world(im, 5.5, 4.5, 3.5)), 1e-9);
  // Label volumes in world units are unchanged (k^3 voxels of 1/k^3 the volume).
  const auto a = count_labels(im), b = count_labels(up);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t n = 0; n < a.size(); ++n) {
    EXPECT_EQ(a[n].label, b[n].label);
    EXPECT_EQ(b[n].voxels, 8 * a[n].voxels);
  }
}

TEST(Upsample, FactorOneIsACopyAndZeroIsRefused) {
  const Image3 im = random_image({3, 3, 2}, 1);
  const Image3 up = test::upsample(im, 1);
  EXPECT_EQ(up.dims, im.dims);
  EXPECT_EQ(up.labels, im.labels);
  for (int a = 0; a < 3; ++a) {
    EXPECT_DOUBLE_EQ(up.frame.origin[a], im.frame.origin[a]);
    EXPECT_DOUBLE_EQ(up.frame.spacing[a], im.frame.spacing[a]);
  }
  EXPECT_THROW(test::upsample(im, 0), std::invalid_argument);
}

TEST(Upsample, CropToolUpsamplesAfterStepping) {
  // INR keeps origin and spacing exactly (identity direction only).
  Image3 im = random_image({7, 6, 5}, 11);
  im.frame.direction = Frame<3>::identity().direction;
  const std::string in = test::tmp_path("in.inr"), out = test::tmp_path("out.inr"), out2 = test::tmp_path("out2.inr");
  ASSERT_TRUE(write_label_image(im, in).ok());

  auto r = test::run(test::kTestTool, "crop " + in + " -o " + out + " --upsample 2");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "14x12x10\n");
  auto back = read_label_image_3d(out);
  ASSERT_TRUE(back.ok()) << back.error();
  const Image3 want = test::upsample(im, 2);
  EXPECT_EQ(back->dims, want.dims);
  EXPECT_EQ(back->labels, want.labels);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(back->frame.origin[a], want.frame.origin[a], 1e-9);
    EXPECT_NEAR(back->frame.spacing[a], want.frame.spacing[a], 1e-9);
  }

  // --step 2 keeps voxels 0, 2, 4, 6 per axis (4x3x3), then --upsample 3 makes 12x9x9.
  r = test::run(test::kTestTool, "crop " + in + " -o " + out2 + " --step 2 --upsample 3");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "12x9x9\n");
  auto b2 = read_label_image_3d(out2);
  ASSERT_TRUE(b2.ok()) << b2.error();
  for (std::int64_t z = 0; z < 9; ++z)
    for (std::int64_t y = 0; y < 9; ++y)
      for (std::int64_t x = 0; x < 12; ++x) ASSERT_EQ(b2->at({x, y, z}), im.at({2 * (x / 3), 2 * (y / 3), 2 * (z / 3)}));
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(b2->frame.spacing[a], im.frame.spacing[a] * 2 / 3, 1e-9);

  r = test::run(test::kTestTool, "crop " + in + " -o " + out + " --upsample 0");
  EXPECT_NE(r.code, 0);
}
