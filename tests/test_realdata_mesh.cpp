// hord mesh on real segmentations: the aal atlas (116 labels, pinches) and
// CGAL's liver (anisotropic, noisy, a 2-voxel label). Full images at one
// setting (the benchmark runs the whole matrix, see bench/run_benchmark.sh);
// crops holding many labels for the other bounds and angles.
#include <gtest/gtest.h>

#include <algorithm>

#include "hord/image_io.hpp"
#include "hord/mesher.hpp"
#include "support/paths.hpp"

using namespace hord;

namespace {
std::string failures(const CheckReport& r) {
  std::string s;
  for (std::size_t i = 0; i < r.failures.size() && i < 20; ++i) s += r.failures[i] + "\n";
  return s;
}

// A box of the image (voxel index ranges), keeping its frame.
Image3 crop(const Image3& im, IVec<3> lo, IVec<3> size) {
  Image3 out;
  out.dims = size;
  out.frame = im.frame;
  Vec<3> o{};
  for (int a = 0; a < 3; ++a) o[a] = static_cast<double>(lo[a]);
  out.frame.origin = im.frame.to_world(o);
  out.labels.resize(static_cast<std::size_t>(size[0] * size[1] * size[2]));
  std::size_t k = 0;
  for (std::int64_t z = 0; z < size[2]; ++z)
    for (std::int64_t y = 0; y < size[1]; ++y)
      for (std::int64_t x = 0; x < size[0]; ++x) out.labels[k++] = im.at({lo[0] + x, lo[1] + y, lo[2] + z});
  return out;
}

void expect_guarantees(const Image3& im, double h, double angle, bool decimate, const std::string& what,
                       double max_ratio = 1.0) {
  MeshOptions o;
  o.h_im = o.h_mi = h;
  o.angle = angle;
  o.decimate = decimate;
  auto r = make_mesh(im, o);
  ASSERT_TRUE(r.ok()) << what << ": " << r.error();
  ASSERT_TRUE(r->verification.has_value());
  const auto& v = *r->verification;
  EXPECT_TRUE(v.passed()) << what << " H=" << h << " angle=" << angle << "\n" << failures(v);
  EXPECT_TRUE(v.validity.valid());
  EXPECT_TRUE(v.topology_mismatches.empty());
  EXPECT_GE(v.quality.min_angle, decimate ? angle : 35.26);
  // No label is dropped.
  EXPECT_EQ(v.mesh_topology.materials.size(), v.image_topology.materials.size());
  if (decimate)
    EXPECT_LE(static_cast<double>(r->mesh.cells.size()), max_ratio * static_cast<double>(r->filled_cells))
        << what << ": " << r->mesh.cells.size() << " of " << r->filled_cells;
  std::cout << what << " H=" << h << " angle=" << angle << ": filled " << r->filled_cells << ", output "
            << r->mesh.cells.size() << " tetrahedra, min dihedral " << v.quality.min_angle << ", h(M,I) <= "
            << v.fidelity.worst_mesh_to_image.hi << ", h(I,M) <= " << v.fidelity.worst_image_to_mesh.hi << "\n";
}
}  // namespace

TEST(RealDataMesh, AalFull) {
  HORD_REQUIRE_FILE(test::kAal);
  auto im = read_label_image_3d(test::kAal);
  ASSERT_TRUE(im.ok()) << im.error();
  expect_guarantees(*im, 2.0, 15.0, true, "aal", 0.25);
}

TEST(RealDataMesh, LiverFull) {
  HORD_REQUIRE_FILE(test::kLiver);
  auto im = read_label_image_3d(test::kLiver);
  ASSERT_TRUE(im.ok()) << im.error();
  expect_guarantees(*im, 2.0, 15.0, true, "liver", 0.25);
}

TEST(RealDataMesh, AalCropMatrix) {
  HORD_REQUIRE_FILE(test::kAal);
  auto im = read_label_image_3d(test::kAal);
  ASSERT_TRUE(im.ok());
  // A 40^3 box through the middle of the brain: dozens of labels, junctions, pinches.
  const Image3 c = crop(*im, {70, 90, 60}, {40, 40, 40});
  for (double h : {0.0, 1.0, 2.0}) {
    expect_guarantees(c, h, 15.0, false, "aal crop (fill)");
    for (double a : {10.0, 15.0, 19.47}) expect_guarantees(c, h, a, true, "aal crop");
  }
}

TEST(RealDataMesh, LiverCropMatrix) {
  HORD_REQUIRE_FILE(test::kLiver);
  auto im = read_label_image_3d(test::kLiver);
  ASSERT_TRUE(im.ok());
  // The box around the 2-voxel label 84 and its neighbours.
  IVec<3> lo{0, 0, 0}, hi{0, 0, 0};
  bool found = false;
  for (std::int64_t z = 0; z < im->dims[2]; ++z)
    for (std::int64_t y = 0; y < im->dims[1]; ++y)
      for (std::int64_t x = 0; x < im->dims[0]; ++x)
        if (im->at({x, y, z}) == 84) {
          if (!found) lo = hi = {x, y, z};
          found = true;
          lo = {std::min(lo[0], x), std::min(lo[1], y), std::min(lo[2], z)};
          hi = {std::max(hi[0], x), std::max(hi[1], y), std::max(hi[2], z)};
        }
  ASSERT_TRUE(found);
  IVec<3> start{}, size{};
  for (int a = 0; a < 3; ++a) {
    start[a] = std::max<std::int64_t>(0, lo[a] - 20);
    size[a] = std::min<std::int64_t>(im->dims[a] - start[a], hi[a] - lo[a] + 41);
  }
  const Image3 c = crop(*im, start, size);
  for (double h : {0.0, 1.0, 2.0}) {
    expect_guarantees(c, h, 15.0, false, "liver crop (fill)");
    for (double a : {10.0, 15.0, 19.47}) expect_guarantees(c, h, a, true, "liver crop");
  }
}
