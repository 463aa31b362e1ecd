// Reading real label images: the AAL atlas (NIfTI, mricron-data) and CGAL's
// liver and sample INR files (libcgal-dev's data.tar.gz).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>

#include "hord/image_io.hpp"
#include "support/paths.hpp"

using namespace hord;
using hord::test::kAal;
using hord::test::kLiver;
using hord::test::tmp_path;

namespace {
const std::string kCgalData = "/usr/share/doc/libcgal-dev/data.tar.gz";

std::int64_t nonzero(const Image3& im) {
  std::int64_t n = 0;
  for (Label l : im.labels) n += l != 0;
  return n;
}
}  // namespace

TEST(RealData, AalAtlas) {
  HORD_REQUIRE_FILE(kAal);
  auto r = read_label_image_3d(kAal);
  ASSERT_TRUE(r.ok()) << r.error();
  const Image3& im = *r;
  EXPECT_EQ(im.dims, (IVec<3>{181, 217, 181}));
  EXPECT_EQ(im.frame.spacing, (Vec<3>{1, 1, 1}));
  // The file's sform is RAS: identity axes, origin (-90, -125, -71). ITK, and
  // so we, report LPS: x and y negated.
  EXPECT_EQ(im.frame.origin, (Vec<3>{90, 125, -71}));
  EXPECT_EQ(im.frame.direction, (std::array<double, 9>{-1, 0, 0, 0, -1, 0, 0, 0, 1}));
  const auto counts = count_labels(im);
  EXPECT_EQ(counts.size(), 117u);
  EXPECT_EQ(counts.front().label, 0);
  EXPECT_EQ(counts.back().label, 116);
  EXPECT_EQ(nonzero(im), 1479969);

  // Through our NIfTI writer and back: identical (the values are float-exact).
  for (const char* ext : {".nii.gz", ".nii"}) {
    const std::string path = tmp_path(std::string("aal") + ext);
    ASSERT_TRUE(write_label_image(im, path).ok());
    auto back = read_label_image_3d(path);
    ASSERT_TRUE(back.ok()) << back.error();
    EXPECT_EQ(back->dims, im.dims);
    EXPECT_EQ(back->frame.origin, im.frame.origin);
    EXPECT_EQ(back->frame.spacing, im.frame.spacing);
    EXPECT_EQ(back->frame.direction, im.frame.direction);
    EXPECT_TRUE(back->labels == im.labels);
  }
  // INR has no direction: the flipped axes cannot be stored.
  const std::string inr = tmp_path("aal.inr");
  auto w = write_label_image(im, inr);
  EXPECT_FALSE(w.ok());
  EXPECT_FALSE(std::filesystem::exists(inr));
}

TEST(RealData, Liver) {
  HORD_REQUIRE_FILE(kLiver);
  auto r = read_label_image(kLiver);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_TRUE(std::holds_alternative<Image3>(*r));
  const Image3& im = std::get<Image3>(*r);
  EXPECT_EQ(im.dims, (IVec<3>{438, 353, 165}));
  EXPECT_EQ(im.frame.spacing, (Vec<3>{0.617188, 0.617188, 1.33333}));  // as written in the header
  EXPECT_EQ(im.frame.origin, (Vec<3>{0, 0, 0}));
  EXPECT_TRUE(im.frame.direction_is_identity());
  // Measured; label 84 has just 2 voxels.
  const auto counts = count_labels(im);
  ASSERT_EQ(counts.size(), 5u);
  const std::pair<Label, std::int64_t> expect[] = {
      {0, 22019024}, {84, 2}, {85, 17702}, {127, 314086}, {255, 3160496}};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(counts[i].label, expect[i].first);
    EXPECT_EQ(counts[i].voxels, expect[i].second) << "label " << expect[i].first;
  }

  // INR round trip is exact; NIfTI keeps the spacing only to float precision.
  for (const char* ext : {".inr.gz", ".inr"}) {
    const std::string path = tmp_path(std::string("liver") + ext);
    ASSERT_TRUE(write_label_image(im, path).ok());
    auto back = read_label_image_3d(path);
    ASSERT_TRUE(back.ok()) << back.error();
    EXPECT_EQ(back->dims, im.dims);
    EXPECT_EQ(back->frame.spacing, im.frame.spacing);
    EXPECT_TRUE(back->labels == im.labels);
  }
  const std::string nii = tmp_path("liver.nii.gz");
  ASSERT_TRUE(write_label_image(im, nii).ok());
  auto back = read_label_image_3d(nii);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_TRUE(back->labels == im.labels);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(back->frame.spacing[a], im.frame.spacing[a], 1e-6);
}

TEST(RealData, CgalSampleInrFiles) {
  HORD_REQUIRE_FILE(kCgalData);
  const std::string dir = tmp_path("cgal");
  std::filesystem::create_directories(dir);
  const std::string cmd = "tar xzf '" + kCgalData + "' -C '" + dir +
                          "' --strip-components=2 data/images/12323.inr data/images/420.inr "
                          "data/images/skull_2.9.inr data/images/small-scalar.inr";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  // Tiny 2x2x2 uint8 label images used by CGAL's own tests.
  auto a = read_label_image_3d(dir + "/12323.inr");
  ASSERT_TRUE(a.ok()) << a.error();
  EXPECT_EQ(a->dims, (IVec<3>{2, 2, 2}));
  EXPECT_EQ(a->frame.spacing, (Vec<3>{100, 100, 100}));
  EXPECT_EQ(a->labels, (std::vector<Label>{0, 0, 0, 1, 2, 3, 2, 3}));
  auto b = read_label_image_3d(dir + "/420.inr");
  ASSERT_TRUE(b.ok()) << b.error();
  EXPECT_EQ(b->labels, (std::vector<Label>{4, 4, 4, 4, 2, 2, 0, 0}));
  // Grey-level float images, not labels: refused with the voxel named.
  auto skull = read_label_image(dir + "/skull_2.9.inr");
  ASSERT_FALSE(skull.ok());
  EXPECT_NE(skull.error().find("voxel (0, 0, 0) has value"), std::string::npos) << skull.error();
  // small-scalar.inr has a header shorter than 256 bytes; its values are not labels.
  auto small = read_label_image(dir + "/small-scalar.inr");
  ASSERT_FALSE(small.ok());
  EXPECT_NE(small.error().find("voxel (1, 0, 0) has value -2"), std::string::npos) << small.error();
}
