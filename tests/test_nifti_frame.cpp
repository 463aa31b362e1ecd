// NIfTI frame safety: small NIfTI-1 files written byte by byte, whose qform and
// sform agree or disagree; what the reader reports, ITK's choice, the
// --nifti-frame choice, and hord info / mesh / check on them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"
#include "hord/nifti_frame.hpp"
#include "support/paths.hpp"
#include "support/run.hpp"

using namespace hord;
using hord::test::kCli;
using hord::test::run;
using hord::test::tmp_path;

namespace {

// The fields of a NIfTI-1 header that matter here (uint8 voxels).
struct Nifti {
  int ndim = 3;
  std::array<int, 3> dims{6, 5, 4};
  std::array<float, 4> pixdim{1, 1, 1, 1};  // qfac, dx, dy, dz
  int qform_code = 0, sform_code = 0;
  std::array<float, 6> quatern{0, 0, 0, 0, 0, 0};  // b, c, d, qoffset x, y, z
  std::array<float, 12> srow{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
};

template <class T>
void put(std::vector<char>& h, std::size_t at, T v) {
  std::memcpy(h.data() + at, &v, sizeof(T));
}

// Writes the header and a voxel block of label 1 in the middle (label 0 elsewhere).
void write_nifti(const std::string& path, const Nifti& n) {
  std::vector<char> h(352, 0);
  put<std::int32_t>(h, 0, 348);
  put<std::int16_t>(h, 40, static_cast<std::int16_t>(n.ndim));
  for (int a = 0; a < 3; ++a) put<std::int16_t>(h, 42 + 2 * a, static_cast<std::int16_t>(a < n.ndim ? n.dims[a] : 1));
  for (int a = 3; a < 7; ++a) put<std::int16_t>(h, 42 + 2 * a, 1);
  put<std::int16_t>(h, 70, 2);  // DT_UINT8
  put<std::int16_t>(h, 72, 8);
  for (int k = 0; k < 4; ++k) put<float>(h, 76 + 4 * k, n.pixdim[k]);
  put<float>(h, 108, 352.0f);
  put<float>(h, 112, 1.0f);  // scl_slope
  h[123] = 2;                // mm
  put<std::int16_t>(h, 252, static_cast<std::int16_t>(n.qform_code));
  put<std::int16_t>(h, 254, static_cast<std::int16_t>(n.sform_code));
  for (int k = 0; k < 6; ++k) put<float>(h, 256 + 4 * k, n.quatern[k]);
  for (int k = 0; k < 12; ++k) put<float>(h, 280 + 4 * k, n.srow[k]);
  std::memcpy(h.data() + 344, "n+1\0", 4);
  const int nz = n.ndim == 3 ? n.dims[2] : 1;
  std::vector<char> data(static_cast<std::size_t>(n.dims[0] * n.dims[1] * nz), 0);
  for (int k = 0; k < nz; ++k)
    for (int j = 1; j < n.dims[1] - 1; ++j)
      for (int i = 1; i < n.dims[0] - 1; ++i)
        if (nz == 1 || (k >= 1 && k < nz - 1)) data[static_cast<std::size_t>((k * n.dims[1] + j) * n.dims[0] + i)] = 1;
  std::ofstream f(path, std::ios::binary);
  f.write(h.data(), static_cast<std::streamsize>(h.size()));
  f.write(data.data(), static_cast<std::streamsize>(data.size()));
}

// HarvardOxford-cort-maxprob-thr0-1mm's two transforms (mricron-data): both
// "aligned", the qform a 180° turn about y with qfac -1, the sform the same
// axes 126 mm and 72 mm further along y and z.
Nifti harvard_like() {
  Nifti n;
  n.pixdim = {-1, 1, 1, 1};
  n.qform_code = n.sform_code = 2;
  n.quatern = {0, 1, 0, 90, 0, 0};
  n.srow = {-1, 0, 0, 90, 0, 1, 0, -126, 0, 0, 1, -72};
  return n;
}

double origin_distance(const Vec<3>& a, const Vec<3>& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

Frame<3> frame_of(const NiftiAffine& m) {
  auto f = frame_of_nifti_affine(m);
  EXPECT_TRUE(f.ok()) << f.error();
  return f.ok() ? *f : Frame<3>::identity();
}

}  // namespace

TEST(NiftiFrame, ReadsBothTransforms) {
  const auto path = tmp_path("harvard.nii");
  write_nifti(path, harvard_like());
  auto t = read_nifti_transforms(path);
  ASSERT_TRUE(t.ok()) << t.error();
  ASSERT_TRUE(t->has_value());
  const auto& x = **t;
  EXPECT_EQ(x.qform_code, 2);
  EXPECT_EQ(x.sform_code, 2);
  EXPECT_EQ(x.dims, (std::array<std::int64_t, 3>{6, 5, 4}));
  // The quaternion (0, 1, 0) with qfac -1 is diag(-1, 1, 1): the sform's axes.
  const NiftiAffine q{-1, 0, 0, 90, 0, 1, 0, 0, 0, 0, 1, 0};
  for (std::size_t k = 0; k < 12; ++k) EXPECT_NEAR(x.qform[k], q[k], 1e-6) << k;
  EXPECT_NEAR(x.corner_distance_mm(), std::hypot(126.0, 72.0), 1e-4);  // 145.1 mm
  EXPECT_TRUE(x.disagree());
  // Not NIfTI: no transforms, no error.
  const auto inr = tmp_path("x.inr");
  Image3 im;
  im.dims = {2, 2, 2};
  im.labels.assign(8, 1);
  ASSERT_TRUE(write_label_image(im, inr).ok());
  auto none = read_nifti_transforms(inr);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
}

TEST(NiftiFrame, ItkChoiceIsNamedAndTheDisagreementWarned) {
  const auto path = tmp_path("harvard.nii");
  write_nifti(path, harvard_like());
  ImageReadInfo info;
  auto im = read_label_image(path, {}, &info);
  ASSERT_TRUE(im.ok()) << im.error();
  ASSERT_TRUE(info.nifti);
  ASSERT_TRUE(info.frame_source == "qform" || info.frame_source == "sform") << info.frame_source;
  const auto& f = std::get<Image3>(im.value()).frame;
  const auto& used = info.frame_source == "qform" ? info.nifti->qform : info.nifti->sform;
  EXPECT_LT(corner_distance(f, frame_of(used), info.nifti->dims), 1e-4);
  EXPECT_NE(info.warning.find(path), std::string::npos) << info.warning;
  EXPECT_NE(info.warning.find("145.1 mm"), std::string::npos) << info.warning;
  EXPECT_NE(info.warning.find("using the " + info.frame_source), std::string::npos) << info.warning;
  EXPECT_EQ(info.warning.find('\n'), std::string::npos);
}

TEST(NiftiFrame, ChoosingQformOrSform) {
  const auto path = tmp_path("harvard.nii");
  write_nifti(path, harvard_like());
  ImageReadOptions o;
  ImageReadInfo info;
  o.nifti_frame = NiftiFrame::Qform;
  auto q = read_label_image(path, o, &info);
  ASSERT_TRUE(q.ok()) << q.error();
  EXPECT_TRUE(info.warning.empty()) << info.warning;
  EXPECT_EQ(info.frame_source, "qform");
  o.nifti_frame = NiftiFrame::Sform;
  auto s = read_label_image(path, o, &info);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ(info.frame_source, "sform");
  const auto& fq = std::get<Image3>(q.value()).frame;
  const auto& fs = std::get<Image3>(s.value()).frame;
  // ITK's LPS: RAS (90, 0, 0) and (90, -126, -72) become (-90, 0, 0) and (-90, 126, -72).
  EXPECT_LT(origin_distance(fq.origin, {-90, 0, 0}), 1e-5);
  EXPECT_LT(origin_distance(fs.origin, {-90, 126, -72}), 1e-5);
  const std::array<double, 9> dir{1, 0, 0, 0, -1, 0, 0, 0, 1};  // RAS diag(-1, 1, 1) in LPS
  for (std::size_t k = 0; k < 9; ++k) {
    EXPECT_NEAR(fq.direction[k], dir[k], 1e-6) << k;
    EXPECT_NEAR(fs.direction[k], dir[k], 1e-6) << k;
  }
  EXPECT_EQ(fs.spacing, (Vec<3>{1, 1, 1}));
  EXPECT_EQ(std::get<Image3>(q.value()).labels, std::get<Image3>(s.value()).labels);
}

TEST(NiftiFrame, AgreeingOrSingleTransforms) {
  Nifti n;
  n.qform_code = n.sform_code = 1;
  n.pixdim = {1, 2, 2, 3};
  n.quatern = {0, 0, 0, 5, 6, 7};
  n.srow = {2, 0, 0, 5, 0, 2, 0, 6, 0, 0, 3, 7};
  const auto path = tmp_path("agree.nii");
  write_nifti(path, n);
  ImageReadInfo info;
  auto im = read_label_image(path, {}, &info);
  ASSERT_TRUE(im.ok()) << im.error();
  EXPECT_TRUE(info.warning.empty()) << info.warning;
  ASSERT_TRUE(info.nifti);
  EXPECT_FALSE(info.nifti->disagree());
  EXPECT_LT(info.nifti->corner_distance_mm(), 1e-5);
  EXPECT_FALSE(info.frame_source.empty());

  // Only a qform: no sform to choose.
  n.sform_code = 0;
  const auto qonly = tmp_path("qonly.nii");
  write_nifti(qonly, n);
  im = read_label_image(qonly, {}, &info);
  ASSERT_TRUE(im.ok()) << im.error();
  EXPECT_TRUE(info.warning.empty());
  EXPECT_EQ(info.frame_source, "qform");
  ImageReadOptions o;
  o.nifti_frame = NiftiFrame::Sform;
  auto s = read_label_image(qonly, o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("no sform"), std::string::npos) << s.error();
  EXPECT_NE(s.error().find(qonly), std::string::npos) << s.error();
  o.nifti_frame = NiftiFrame::Qform;
  EXPECT_TRUE(read_label_image(qonly, o).ok());

  // A sheared sform cannot be a rigid frame.
  n.sform_code = 2;
  n.srow = {1, 0.5f, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  const auto shear = tmp_path("shear.nii");
  write_nifti(shear, n);
  o.nifti_frame = NiftiFrame::Sform;
  s = read_label_image(shear, o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("shear"), std::string::npos) << s.error();

  // --nifti-frame on a file that is not NIfTI.
  const auto inr = tmp_path("x.inr");
  Image3 box;
  box.dims = {2, 2, 2};
  box.labels.assign(8, 1);
  ASSERT_TRUE(write_label_image(box, inr).ok());
  s = read_label_image(inr, o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("NIfTI"), std::string::npos) << s.error();
}

TEST(NiftiFrame, TwoDimensionalFile) {
  Nifti n = harvard_like();
  n.ndim = 2;
  const auto path = tmp_path("flat.nii");
  write_nifti(path, n);
  ImageReadInfo info;
  auto im = read_label_image(path, {}, &info);
  ASSERT_TRUE(im.ok()) << im.error();
  ASSERT_TRUE(std::holds_alternative<Image2>(im.value()));
  EXPECT_FALSE(info.warning.empty());
  ImageReadOptions o;
  o.nifti_frame = NiftiFrame::Sform;
  auto s = read_label_image(path, o);
  ASSERT_TRUE(s.ok()) << s.error();
  const auto& f = std::get<Image2>(s.value()).frame;
  EXPECT_NEAR(f.origin[0], -90, 1e-5);
  EXPECT_NEAR(f.origin[1], 126, 1e-5);
  EXPECT_NEAR(f.direction[0], 1, 1e-6);
  EXPECT_NEAR(f.direction[3], -1, 1e-6);
}

TEST(NiftiFrame, CommandLine) {
  const auto path = tmp_path("harvard.nii");
  write_nifti(path, harvard_like());
  auto r = run(kCli, "info " + path + " --no-topology");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("NIfTI qform (code 2, aligned)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("NIfTI sform (code 2, aligned)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("DISAGREE"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("145.1 mm"), std::string::npos) << r.out;

  const auto itk = tmp_path("itk.vtu"), q = tmp_path("q.vtu"), s = tmp_path("s.vtu");
  r = run(kCli, "mesh " + path + " -o " + itk + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("145.1 mm"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--nifti-frame qform|sform"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  r = run(kCli, "mesh " + path + " -o " + q + " -q --nifti-frame qform");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  r = run(kCli, "mesh " + path + " -o " + s + " -q --nifti-frame sform");
  ASSERT_EQ(r.code, 0) << r.err;
  // The two meshes are the same up to the 145 mm shift between the frames.
  auto mq = read_mesh(q), ms = read_mesh(s);
  ASSERT_TRUE(mq.ok() && ms.ok());
  const auto& pq = std::get<Mesh<3>>(mq.value()).points;
  const auto& ps = std::get<Mesh<3>>(ms.value()).points;
  ASSERT_EQ(pq.size(), ps.size());
  for (std::size_t i = 0; i < pq.size(); ++i) {
    EXPECT_NEAR(ps[i][0] - pq[i][0], 0, 1e-9);
    EXPECT_NEAR(ps[i][1] - pq[i][1], 126, 1e-9);
    EXPECT_NEAR(ps[i][2] - pq[i][2], -72, 1e-9);
  }
  // hord check: each mesh fits the image in its own frame only.
  r = run(kCli, "check " + path + " " + s + " --nifti-frame sform --hausdorff 1 -q");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  r = run(kCli, "check " + path + " " + s + " --nifti-frame qform --hausdorff 1 -q");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  r = run(kCli, "check " + path + " " + itk + " --hausdorff 1 -q");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("145.1 mm"), std::string::npos) << r.err;
  r = run(kCli, "mesh " + path + " -o " + s + " -q --nifti-frame bogus");
  EXPECT_EQ(r.code, 2);
}
