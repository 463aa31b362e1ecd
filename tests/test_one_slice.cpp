// One-slice volumes: a 3D image one voxel thick along one axis is meshed (and
// checked) in 2D as that slice, in the image's world frame; --3d keeps the slab.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"
#include "hord/phantom.hpp"
#include "hord/slice.hpp"
#include "support/paths.hpp"
#include "support/run.hpp"

using namespace hord;
using hord::test::kCli;
using hord::test::run;
using hord::test::tmp_path;

namespace {
// The 2D disk-with-a-hole phantom as an image one voxel thick along `axis`.
Image3 thin(int axis, int n = 24) {
  auto p = make_phantom("disk_hole", n);
  EXPECT_TRUE(p.ok());
  const auto& d = std::get<Image2>(p.value());
  Image3 im;
  im.dims = {1, 1, 1};
  const int a = axis == 0 ? 1 : 0, b = axis == 2 ? 1 : 2;
  im.dims[a] = d.dims[0];
  im.dims[b] = d.dims[1];
  im.labels.resize(static_cast<std::size_t>(im.size()));
  for (std::int64_t j = 0; j < d.dims[1]; ++j)
    for (std::int64_t i = 0; i < d.dims[0]; ++i) {
      IVec<3> x{0, 0, 0};
      x[a] = i, x[b] = j;
      im.labels[static_cast<std::size_t>(im.linear(x))] = d.at({i, j});
    }
  im.frame.origin = {5, 6, 7};
  im.frame.spacing = {1, 1, 1};
  im.frame.spacing[axis] = 2;
  return im;
}
}  // namespace

TEST(OneSlice, AxisDetection) {
  Image3 im;
  for (auto [dims, axis] : {std::pair{IVec<3>{5, 4, 1}, 2}, {IVec<3>{1, 4, 5}, 0}, {IVec<3>{4, 1, 5}, 1},
                            {IVec<3>{5, 1, 1}, -1}, {IVec<3>{5, 4, 3}, -1}, {IVec<3>{1, 1, 1}, -1}}) {
    im.dims = dims;
    EXPECT_EQ(single_slice_axis(im), axis) << dims[0] << " " << dims[1] << " " << dims[2];
  }
}

TEST(OneSlice, TheSliceInTheWorldFrame) {
  for (int axis = 0; axis < 3; ++axis) {
    const Image3 im = thin(axis);
    const auto one = as_one_slice(im, "meshing");
    ASSERT_TRUE(one.image) << axis;
    EXPECT_NE(one.note.find(std::string("one voxel thick along ") + "xyz"[axis]), std::string::npos) << one.note;
    EXPECT_NE(one.note.find("meshing it in 2D"), std::string::npos) << one.note;
    auto sl = extract_slice(im, axis, 0);
    ASSERT_TRUE(sl.ok());
    EXPECT_EQ(one.image->labels, sl->labels);
    EXPECT_EQ(one.image->frame.origin, sl->frame.origin);
    // Voxel (i, j) of the slice is where the volume has it, with the thin axis's coordinate dropped.
    const int a = axis == 0 ? 1 : 0, b = axis == 2 ? 1 : 2;
    Vec<3> idx{0, 0, 0};
    idx[a] = 3, idx[b] = 4;
    const auto w3 = im.frame.to_world(idx);
    const auto w2 = one.image->frame.to_world({3, 4});
    EXPECT_EQ(w2[0], w3[a]);
    EXPECT_EQ(w2[1], w3[b]);
  }
  // Not thin: nothing to do, nothing to say.
  Image3 cube;
  cube.dims = {3, 3, 3};
  cube.labels.assign(27, 1);
  const auto none = as_one_slice(cube);
  EXPECT_FALSE(none.image);
  EXPECT_TRUE(none.note.empty());
  // An oblique thin axis cannot be dropped: the slab stays 3D, and the note says so.
  Image3 oblique = thin(2);
  const double c = std::sqrt(0.5);
  oblique.frame.direction = {c, 0, -c, 0, 1, 0, c, 0, c};
  const auto o = as_one_slice(oblique);
  EXPECT_FALSE(o.image);
  EXPECT_NE(o.note.find("oblique"), std::string::npos) << o.note;
}

TEST(OneSlice, CommandLine) {
  const auto img = tmp_path("thin.nii.gz");
  ASSERT_TRUE(write_label_image(thin(2), img).ok());
  auto back = read_label_image(img);
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_TRUE(std::holds_alternative<Image3>(back.value())) << "an N x M x 1 NIfTI reads as 3D";

  const auto flat = tmp_path("flat.vtu"), sliced = tmp_path("sliced.vtu"), slab = tmp_path("slab.vtu");
  auto r = run(kCli, "mesh " + img + " -o " + flat + " --angle 20 -q");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("one voxel thick along z: meshing it in 2D"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  ASSERT_EQ(run(kCli, "mesh " + img + " -o " + sliced + " --angle 20 --slice z=0 -q").code, 0);
  auto mf = read_mesh(flat), ms = read_mesh(sliced);
  ASSERT_TRUE(mf.ok() && ms.ok());
  ASSERT_TRUE(std::holds_alternative<Mesh<2>>(mf.value()));
  const auto& a = std::get<Mesh<2>>(mf.value());
  const auto& b = std::get<Mesh<2>>(ms.value());
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.cells, b.cells);
  // World frame: x from 5 - 0.5 and y from 6 - 0.5 on (the disk does not touch the border).
  double xmin = 1e9, ymin = 1e9;
  for (const auto& p : a.points) xmin = std::min(xmin, p[0]), ymin = std::min(ymin, p[1]);
  EXPECT_GT(xmin, 4.5);
  EXPECT_GT(ymin, 5.5);
  EXPECT_LT(xmin, 5 + 24);

  r = run(kCli, "check " + img + " " + flat + " --angle 20 --hausdorff 1 -q");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("checking it in 2D"), std::string::npos) << r.err;

  r = run(kCli, "mesh " + img + " -o " + slab + " --3d --hausdorff 0 -q");  // exact: z = 7 -/+ 1
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("one voxel thick"), std::string::npos) << r.err;
  auto m3 = read_mesh(slab);
  ASSERT_TRUE(m3.ok());
  ASSERT_TRUE(std::holds_alternative<Mesh<3>>(m3.value()));
  double zmin = 1e9, zmax = -1e9;
  for (const auto& p : std::get<Mesh<3>>(m3.value()).points) zmin = std::min(zmin, p[2]), zmax = std::max(zmax, p[2]);
  EXPECT_DOUBLE_EQ(zmin, 6.0);
  EXPECT_DOUBLE_EQ(zmax, 8.0);
  // A 3D mesh is checked against the slab, with or without --3d.
  EXPECT_EQ(run(kCli, "check " + img + " " + slab + " --angle 15 --hausdorff 0 -q").code, 0);
  EXPECT_EQ(run(kCli, "check " + img + " " + slab + " --3d --angle 15 --hausdorff 0 -q").code, 0);
  // --3d with a 2D mesh: the dimensions differ.
  EXPECT_EQ(run(kCli, "check " + img + " " + flat + " --3d -q").code, 2);
}
