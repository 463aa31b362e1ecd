// 2D HORD on slices of the aal atlas (many labels, pinches, one-pixel
// regions): every bound and angle up to the 45° stencil bound, decimated and
// not, judged by hord check.
#include <gtest/gtest.h>

#include "hord/image_io.hpp"
#include "hord/mesher.hpp"
#include "hord/slice.hpp"
#include "support/paths.hpp"

using namespace hord;

TEST(RealDataMesh2D, AalSlices) {
  HORD_REQUIRE_FILE(test::kAal);
  auto im = read_label_image_3d(test::kAal);
  ASSERT_TRUE(im.ok()) << im.error();
  const std::pair<int, std::int64_t> slices[] = {{2, 90}, {2, 40}, {1, 108}, {0, 60}, {0, 90}};
  for (const auto& [axis, k] : slices) {
    auto sl = extract_slice(*im, axis, k);
    ASSERT_TRUE(sl.ok()) << sl.error();
    const std::string what = std::string("aal ") + "xyz"[axis] + "=" + std::to_string(k);
    for (double h : {0.0, 1.0, 2.0})
      for (double angle : {0.0, 19.47, 30.0, 45.0}) {
        MeshOptions o;
        o.h_im = o.h_mi = h;
        o.angle = angle == 0.0 ? 19.47 : angle;
        o.decimate = angle != 0.0;  // 0: the filled mesh
        auto r = make_mesh(*sl, o);
        ASSERT_TRUE(r.ok()) << what << ": " << r.error();
        const auto& v = *r->verification;
        std::string f;
        for (std::size_t i = 0; i < v.failures.size() && i < 10; ++i) f += v.failures[i] + "\n";
        EXPECT_TRUE(v.passed()) << what << " H=" << h << " angle=" << angle << "\n" << f;
        EXPECT_EQ(v.mesh_topology.materials.size(), v.image_topology.materials.size()) << what;
        EXPECT_GE(v.quality.min_angle, o.decimate ? o.angle : 45.0 - 1e-9) << what;
      }
  }
}
