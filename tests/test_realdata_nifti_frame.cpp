// NIfTI frame safety on a real file: mricron-data's HarvardOxford cortical
// atlas has an "aligned" qform and sform 145 mm apart.
#include <gtest/gtest.h>

#include <cmath>

#include "hord/image_io.hpp"
#include "support/paths.hpp"
#include "support/run.hpp"

using namespace hord;

namespace {
const std::string kHarvard = "/usr/share/mricron/templates/HarvardOxford-cort-maxprob-thr0-1mm.nii.gz";
}

TEST(RealDataNiftiFrame, HarvardOxfordQformAndSformDisagree) {
  HORD_REQUIRE_FILE(kHarvard);
  auto t = read_nifti_transforms(kHarvard);
  ASSERT_TRUE(t.ok()) << t.error();
  ASSERT_TRUE(t->has_value());
  EXPECT_EQ((*t)->qform_code, 2);
  EXPECT_EQ((*t)->sform_code, 2);
  EXPECT_NEAR((*t)->corner_distance_mm(), std::hypot(126.0, 72.0), 1e-3);

  auto r = test::run(test::kCli, "info " + kHarvard + " --no-topology");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("DISAGREE: the corner voxels lie up to 145.1 mm apart; the frame above is the qform"),
            std::string::npos) << r.out;
  // Chosen explicitly, the sform puts the origin 126 mm and 72 mm away (LPS: y and z as in RAS, x negated).
  ImageReadOptions o;
  o.nifti_frame = NiftiFrame::Sform;
  ImageReadInfo info;
  auto s = read_label_image(kHarvard, o, &info);
  ASSERT_TRUE(s.ok()) << s.error();
  const auto& f = std::get<Image3>(s.value()).frame;
  EXPECT_NEAR(f.origin[0], -90, 1e-4);
  EXPECT_NEAR(f.origin[1], 126, 1e-4);
  EXPECT_NEAR(f.origin[2], -72, 1e-4);
  EXPECT_TRUE(info.warning.empty());
}
