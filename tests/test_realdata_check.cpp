// `hord check` on the voxel meshes of real segmentations: aal (181x217x181,
// 116 labels, non-manifold pinches in 103 of them) and CGAL's liver
// (438x353x165, anisotropic, noisy labels).
#include <gtest/gtest.h>

#include <set>

#include "hord/check.hpp"
#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"
#include "support/paths.hpp"
#include "support/voxel_mesher.hpp"

using namespace hord;

namespace {
CheckOptions strict(double h) {
  CheckOptions o;
  o.angle = 19.47;
  o.h_im = o.h_mi = h;
  return o;
}
std::string failures(const CheckReport& r) {
  std::string s;
  for (const auto& f : r.failures) s += f + "\n";
  return s;
}
}  // namespace

TEST(RealDataCheck, AalVoxelMeshIsExact) {
  HORD_REQUIRE_FILE(test::kAal);
  auto im = read_label_image_3d(test::kAal);
  ASSERT_TRUE(im.ok()) << im.error();
  const auto mesh = test::voxel_mesh(*im);
  const auto r = check_mesh(*im, mesh, strict(0.0));
  EXPECT_TRUE(r.passed()) << failures(r);
  EXPECT_EQ(r.image_topology.materials.size(), 116u);
  EXPECT_EQ(r.mesh_topology.materials.size(), 116u);
  EXPECT_TRUE(r.topology_mismatches.empty());
  EXPECT_EQ(r.fidelity.worst_mesh_to_image.hi, 0.0);
  EXPECT_EQ(r.fidelity.worst_image_to_mesh.hi, 0.0);
  EXPECT_NEAR(r.quality.min_angle, 45.0, 1e-9);
  for (const auto& v : r.validity.volumes) EXPECT_NEAR(v.mesh, v.image, 1e-6 * v.image);
  // The pinches are real and survive: 103 labels have voxels meeting only
  // along an edge (two diagonal voxels of the label around a lattice edge, the
  // other two not), and all invariants above still match.
  std::set<Label> pinched;
  const auto& I = *im;
  for (int ax = 0; ax < 3; ++ax) {
    const int b1 = (ax + 1) % 3, b2 = (ax + 2) % 3;
    IVec<3> i{};
    for (i[2] = 0; i[2] < I.dims[2]; ++i[2])
      for (i[1] = 0; i[1] < I.dims[1]; ++i[1])
        for (i[0] = 0; i[0] < I.dims[0]; ++i[0]) {
          auto at = [&](int d1, int d2) {
            IVec<3> j = i;
            j[b1] += d1, j[b2] += d2;
            return I.at_or(j, 0);
          };
          const Label p00 = at(0, 0), p11 = at(1, 1), p01 = at(0, 1), p10 = at(1, 0);
          if (p00 && p00 == p11 && p01 != p00 && p10 != p00) pinched.insert(p00);
          if (p01 && p01 == p10 && p00 != p01 && p11 != p01) pinched.insert(p01);
        }
  }
  EXPECT_EQ(pinched.size(), 103u);
}

TEST(RealDataCheck, LiverVoxelMeshNativeAndIsotropic) {
  HORD_REQUIRE_FILE(test::kLiver);
  auto im = read_label_image_3d(test::kLiver);
  ASSERT_TRUE(im.ok()) << im.error();
  const auto m = test::voxel_mesh(*im);
  CheckOptions native = strict(0.0);  // native voxels: the default
  const auto rn = check_mesh(*im, m, native);
  EXPECT_TRUE(rn.passed()) << failures(rn);
  EXPECT_TRUE(rn.validity.valid());
  EXPECT_LE(rn.fidelity.worst_mesh_to_image.hi, native.tolerance);
  EXPECT_LE(rn.fidelity.worst_image_to_mesh.hi, native.tolerance);
  EXPECT_EQ(rn.image_topology.materials.size(), 4u);  // labels 84 (2 voxels), 85, 127, 255
  // On the isotropic grid (spacing ratio 2.16) the voxel mesh is within one
  // cell and has the same topology.
  CheckOptions resampled = strict(1.0);
  resampled.native = false;
  const auto ri = check_mesh(*im, m, resampled);
  EXPECT_TRUE(ri.passed()) << failures(ri);
}
