// Label-image reading and writing: round trips, every supported format, and
// every kind of bad input (each must give a one-line error naming the file).
#include <gtest/gtest.h>
#include <zlib.h>

#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "hord/image_io.hpp"
#include "io/itk_write_raw.hpp"
#include "support/paths.hpp"

namespace fs = std::filesystem;
using namespace hord;
using hord::io::RawImageSpec;
using hord::io::RawPixel;
using hord::io::RawType;
using hord::test::tmp_path;
using namespace std::string_literals;

namespace {

// ---------------------------------------------------------------- helpers --

// A 3D image with a non-trivial frame whose values survive NIfTI's float32
// storage exactly, and labels that use the whole range when `wide`.
Image3 sample3(bool wide, bool rotated) {
  Image3 im;
  im.dims = {7, 5, 4};
  im.frame.spacing = {0.5, 1.25, 3.0};
  im.frame.origin = {-12.5, 40.25, 7.0};
  if (rotated)  // axis 0 -> +y, axis 1 -> -x, axis 2 -> +z
    im.frame.direction = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  im.labels.resize(static_cast<std::size_t>(im.size()));
  for (std::size_t i = 0; i < im.labels.size(); ++i)
    im.labels[i] = static_cast<Label>(wide ? (i * 9973u) % 65536u : (i * 37u) % 256u);
  if (wide) im.labels[3] = 65535;
  else im.labels[3] = 255;
  im.labels[0] = 0;
  return im;
}

Image2 sample2(bool wide) {
  Image2 im;
  im.dims = {6, 3};
  im.frame.spacing = {0.75, 2.0};
  im.frame.origin = {3.5, -1.0};
  im.frame.direction = {0, -1, 1, 0};  // 90 degrees
  im.labels.resize(18);
  for (std::size_t i = 0; i < 18; ++i) im.labels[i] = static_cast<Label>(wide ? 60000 + i : i * 10);
  return im;
}

template <int D>
void expect_same(const LabelImage<D>& a, const LabelImage<D>& b) {
  EXPECT_EQ(a.dims, b.dims);
  EXPECT_EQ(a.frame.spacing, b.frame.spacing);
  EXPECT_EQ(a.frame.origin, b.frame.origin);
  EXPECT_EQ(a.frame.direction, b.frame.direction);
  EXPECT_TRUE(a.labels == b.labels);
}

// The error of `r`, after checking that it is one: one line, starting with path.
template <class R>
std::string error_of(const R& r, const std::string& path) {
  EXPECT_FALSE(r.ok());
  if (r.ok()) return {};
  const std::string& e = r.error();
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  EXPECT_EQ(e.find('\r'), std::string::npos) << e;
  EXPECT_EQ(e.rfind(path + ": ", 0), 0u) << e;
  return e;
}

#define EXPECT_READ_ERROR(path, fragment)                                   \
  do {                                                                      \
    auto r_ = hord::read_label_image(path);                                 \
    const std::string e_ = error_of(r_, path);                              \
    EXPECT_NE(e_.find(fragment), std::string::npos) << "message: " << e_;   \
  } while (0)

template <class T>
RawType raw_type_of() {
  if constexpr (std::is_same_v<T, std::uint8_t>) return RawType::u8;
  else if constexpr (std::is_same_v<T, std::int8_t>) return RawType::i8;
  else if constexpr (std::is_same_v<T, std::uint16_t>) return RawType::u16;
  else if constexpr (std::is_same_v<T, std::int16_t>) return RawType::i16;
  else if constexpr (std::is_same_v<T, std::uint32_t>) return RawType::u32;
  else if constexpr (std::is_same_v<T, std::int32_t>) return RawType::i32;
  else if constexpr (std::is_same_v<T, std::uint64_t>) return RawType::u64;
  else if constexpr (std::is_same_v<T, std::int64_t>) return RawType::i64;
  else if constexpr (std::is_same_v<T, float>) return RawType::f32;
  else return RawType::f64;
}

// Writes `values` with ITK, of the given sizes (and components), to `path`.
template <class T>
void write_raw(const std::string& path, std::vector<std::int64_t> dims, const std::vector<T>& values,
               RawPixel pixel = RawPixel::scalar, int components = 1, bool compress = false) {
  RawImageSpec spec;
  spec.type = raw_type_of<T>();
  spec.pixel = pixel;
  spec.components = components;
  spec.dims = std::move(dims);
  spec.compress = compress;
  auto r = io::itk_write_raw(path, spec, values.data());
  ASSERT_TRUE(r.ok()) << r.error();
}

std::vector<unsigned char> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const std::string& path, const std::vector<unsigned char>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

void spit(const std::string& path, const std::string& text) {
  spit(path, std::vector<unsigned char>(text.begin(), text.end()));
}

void spit_gz(const std::string& path, const std::vector<unsigned char>& bytes) {
  gzFile f = gzopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(gzwrite(f, bytes.data(), static_cast<unsigned>(bytes.size())), static_cast<int>(bytes.size()));
  ASSERT_EQ(gzclose(f), Z_OK);
}

// NIfTI-1 header fields we patch (little endian, as written on this machine).
void set_nifti_dim(std::vector<unsigned char>& nii, int k, std::int16_t v) {
  std::memcpy(nii.data() + 40 + 2 * k, &v, 2);
}
std::int16_t nifti_datatype(const std::vector<unsigned char>& nii) {
  std::int16_t v;
  std::memcpy(&v, nii.data() + 70, 2);
  return v;
}

// A valid small uncompressed NIfTI file, as bytes.
std::vector<unsigned char> small_nifti(const std::string& path) {
  Image3 im = sample3(false, false);
  EXPECT_TRUE(write_label_image(im, path).ok());
  return slurp(path);
}

std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  return out;
}

// An INR file from header lines (padded to 256 bytes) and raw data.
std::string inr_file(const std::string& keys, const std::string& data, bool pad = true) {
  std::string h = "#INRIMAGE-4#{\n" + keys;
  if (pad) h.append(256 - 4 - h.size() % 256, '\n');
  return h + "##}\n" + data;
}

}  // namespace

// ------------------------------------------------------------ round trips --

struct RoundTripCase {
  std::string ext;
  bool wide;
  bool rotated;
};

class RoundTrip3 : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(RoundTrip3, WriteThenReadIsExact) {
  const auto& c = GetParam();
  const Image3 im = sample3(c.wide, c.rotated);
  const std::string path = tmp_path("image" + c.ext);
  auto w = write_label_image(im, path);
  ASSERT_TRUE(w.ok()) << w.error();
  auto r = read_label_image(path);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_TRUE(std::holds_alternative<Image3>(*r));
  expect_same(std::get<Image3>(*r), im);
  auto r3 = read_label_image_3d(path);
  ASSERT_TRUE(r3.ok()) << r3.error();
  expect_same(*r3, im);
  // Compressed exactly when the name says so.
  const auto head = slurp(path);
  ASSERT_GE(head.size(), 2u);
  const bool gz = head[0] == 0x1f && head[1] == 0x8b;
  EXPECT_EQ(gz, c.ext.size() > 3 && (c.ext.ends_with(".gz") || c.ext.ends_with(".GZ")));
  // Only the file itself is left: the temporary was renamed.
  EXPECT_EQ(files_in(fs::path(path).parent_path().string()), std::vector<std::string>{"image" + c.ext});
}

INSTANTIATE_TEST_SUITE_P(Formats, RoundTrip3,
                         ::testing::Values(RoundTripCase{".nii", false, true}, RoundTripCase{".nii", true, true},
                                           RoundTripCase{".nii.gz", false, true},
                                           RoundTripCase{".nii.gz", true, true},
                                           RoundTripCase{".NII.GZ", true, false}, RoundTripCase{".inr", false, false},
                                           RoundTripCase{".inr", true, false}, RoundTripCase{".inr.gz", false, false},
                                           RoundTripCase{".inr.gz", true, false}),
                         [](const ::testing::TestParamInfo<RoundTripCase>& p) {
                           std::string n = p.param.ext.substr(1) + (p.param.wide ? "_u16" : "_u8") +
                                           (p.param.rotated ? "_rotated" : "");
                           for (char& ch : n)
                             if (ch == '.') ch = '_';
                           return n;
                         });

TEST(RoundTrip, NiftiStoresUint8WhenLabelsFitElseUint16) {
  const std::string p8 = tmp_path("u8.nii"), p16 = tmp_path("u16.nii");
  ASSERT_TRUE(write_label_image(sample3(false, false), p8).ok());
  ASSERT_TRUE(write_label_image(sample3(true, false), p16).ok());
  EXPECT_EQ(nifti_datatype(slurp(p8)), 2);     // DT_UINT8
  EXPECT_EQ(nifti_datatype(slurp(p16)), 512);  // DT_UINT16
}

TEST(RoundTrip, InrStoresUint8WhenLabelsFitElseUint16) {
  const std::string p8 = tmp_path("u8.inr"), p16 = tmp_path("u16.inr");
  ASSERT_TRUE(write_label_image(sample3(false, false), p8).ok());
  ASSERT_TRUE(write_label_image(sample3(true, false), p16).ok());
  EXPECT_EQ(fs::file_size(p8), 256u + 140u);
  EXPECT_EQ(fs::file_size(p16), 256u + 280u);
  const auto bytes = slurp(p8);
  const std::string header(bytes.begin(), bytes.begin() + 256);
  EXPECT_NE(header.find("PIXSIZE=8 bits\n"), std::string::npos);
  EXPECT_NE(header.find("TX=-12.5\nTY=40.25\nTZ=7\n"), std::string::npos) << header;
  EXPECT_EQ(header.substr(252), "##}\n");
}

TEST(RoundTrip, InrKeepsArbitraryDoublesExactly) {
  Image3 im = sample3(false, false);
  im.frame.spacing = {0.1, 1.0 / 3.0, 0.617188};
  im.frame.origin = {-0.3, 1e-7, 12345.678901234567};
  for (const char* ext : {".inr", ".inr.gz"}) {
    const std::string path = tmp_path(std::string("exact") + ext);
    ASSERT_TRUE(write_label_image(im, path).ok());
    auto r = read_label_image_3d(path);
    ASSERT_TRUE(r.ok()) << r.error();
    expect_same(*r, im);
  }
}

TEST(RoundTrip, NiftiGeneralRotationWithinFloatPrecision) {
  // NIfTI stores geometry as float32, so a general rotation comes back to ~1e-7.
  Image3 im = sample3(true, false);
  const double c = std::cos(0.5), s = std::sin(0.5);
  im.frame.direction = {c, -s, 0, s, c, 0, 0, 0, 1};
  im.frame.origin = {-0.3, 0.1, 2.7};
  const std::string path = tmp_path("rot.nii.gz");
  ASSERT_TRUE(write_label_image(im, path).ok());
  auto r = read_label_image_3d(path);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->dims, im.dims);
  EXPECT_TRUE(r->labels == im.labels);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(r->frame.direction[k], im.frame.direction[k], 1e-6);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(r->frame.origin[k], im.frame.origin[k], 1e-6);
    EXPECT_NEAR(r->frame.spacing[k], im.frame.spacing[k], 1e-6);
  }
}

TEST(RoundTrip, Nifti2D) {
  for (bool wide : {false, true}) {
    for (const char* ext : {".nii", ".nii.gz"}) {
      const Image2 im = sample2(wide);
      const std::string path = tmp_path(std::string("flat") + (wide ? "16" : "8") + ext);
      auto w = write_label_image(im, path);
      ASSERT_TRUE(w.ok()) << w.error();
      auto r = read_label_image(path);
      ASSERT_TRUE(r.ok()) << r.error();
      ASSERT_TRUE(std::holds_alternative<Image2>(*r));
      expect_same(std::get<Image2>(*r), im);
      error_of(read_label_image_3d(path), path);
    }
  }
}

TEST(RoundTrip, OverwritesExistingFile) {
  const std::string path = tmp_path("again.nii.gz");
  ASSERT_TRUE(write_label_image(sample3(true, true), path).ok());
  const Image3 second = sample3(false, true);
  ASSERT_TRUE(write_label_image(second, path).ok());
  auto r = read_label_image_3d(path);
  ASSERT_TRUE(r.ok()) << r.error();
  expect_same(*r, second);
}

// ------------------------------------------------------------ write errors --

TEST(WriteErrors, BadTargetsAndImages) {
  const Image3 im = sample3(false, false);
  for (const char* name : {"x.nii.gz", "x.inr"}) {
    const std::string path = tmp_path("nodir") + "/sub/" + name;
    error_of(write_label_image(im, path), path);
    EXPECT_FALSE(fs::exists(path));
  }
  {
    const std::string path = tmp_path("x.vtk");
    EXPECT_NE(error_of(write_label_image(im, path), path).find(".nii.gz"), std::string::npos);
  }
  {
    const std::string path = tmp_path("flat.inr");
    EXPECT_NE(error_of(write_label_image(sample2(false), path), path).find("3D"), std::string::npos);
    EXPECT_FALSE(fs::exists(path));
  }
  {
    const std::string path = tmp_path("rotated.inr");
    EXPECT_NE(error_of(write_label_image(sample3(false, true), path), path).find("rotated"), std::string::npos);
    EXPECT_FALSE(fs::exists(path));
  }
  {
    Image3 bad = im;
    bad.labels.pop_back();
    const std::string path = tmp_path("short.nii");
    error_of(write_label_image(bad, path), path);
    EXPECT_FALSE(fs::exists(path));
  }
  {
    Image3 bad = im;
    bad.frame.spacing[1] = 0;
    const std::string path = tmp_path("flat_spacing.nii");
    EXPECT_NE(error_of(write_label_image(bad, path), path).find("spacing"), std::string::npos);
  }
  {
    Image3 bad = im;
    bad.frame.direction = {1, 0, 0, 0.5, 1, 0, 0, 0, 1};
    const std::string path = tmp_path("skew.nii");
    EXPECT_NE(error_of(write_label_image(bad, path), path).find("orthonormal"), std::string::npos);
  }
  // A failed write leaves the directory clean (no temporaries).
  EXPECT_TRUE(files_in(fs::path(tmp_path("probe")).parent_path().string()).empty());
}

// ---------------------------------------------------------- other formats --

TEST(Formats, NrrdMetaImageTiffPng) {
  std::vector<std::uint8_t> v8(4 * 3 * 2);
  for (std::size_t i = 0; i < v8.size(); ++i) v8[i] = static_cast<std::uint8_t>(i * 10);
  std::vector<std::uint16_t> v16(v8.begin(), v8.end());
  v16[5] = 65535;
  std::vector<std::int32_t> v32(v8.begin(), v8.end());
  v32[7] = 40000;

  struct Case {
    std::string name;
    int dim;
    std::vector<Label> expect;
  };
  const std::vector<Label> l8(v8.begin(), v8.end()), l16(v16.begin(), v16.end()), l32(v32.begin(), v32.end());
  write_raw(tmp_path("a.nrrd"), {4, 3, 2}, v8);
  write_raw(tmp_path("b.nrrd"), {4, 3, 2}, v16, RawPixel::scalar, 1, true);
  write_raw(tmp_path("c.mha"), {4, 3, 2}, v32);
  write_raw(tmp_path("d.mha"), {4, 3, 2}, v16, RawPixel::scalar, 1, true);
  write_raw(tmp_path("e.mhd"), {4, 3, 2}, v8);
  write_raw(tmp_path("f.nhdr"), {4, 3, 2}, v32);
  write_raw(tmp_path("g.tif"), {4, 3, 2}, v16);  // a TIFF stack: 3D
  write_raw(tmp_path("h.tiff"), {6, 4}, v8);
  write_raw(tmp_path("i.png"), {6, 4}, v8);
  write_raw(tmp_path("j.png"), {6, 4}, v16);
  write_raw(tmp_path("k.nrrd"), {6, 4}, v32);
  // Upper-case extensions work too.
  for (const char* name : {"a.nrrd", "c.mha", "g.tif", "i.png"}) {
    std::string upper = name;
    for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    fs::copy_file(tmp_path(name), tmp_path(upper), fs::copy_options::overwrite_existing);
  }
  for (const Case& c : std::vector<Case>{{"a.nrrd", 3, l8},
                                         {"b.nrrd", 3, l16},
                                         {"c.mha", 3, l32},
                                         {"d.mha", 3, l16},
                                         {"e.mhd", 3, l8},
                                         {"f.nhdr", 3, l32},
                                         {"g.tif", 3, l16},
                                         {"h.tiff", 2, l8},
                                         {"i.png", 2, l8},
                                         {"j.png", 2, l16},
                                         {"k.nrrd", 2, l32},
                                         {"A.NRRD", 3, l8},
                                         {"C.MHA", 3, l32},
                                         {"G.TIF", 3, l16},
                                         {"I.PNG", 2, l8}}) {
    SCOPED_TRACE(c.name);
    auto r = read_label_image(tmp_path(c.name));
    ASSERT_TRUE(r.ok()) << r.error();
    if (c.dim == 3) {
      ASSERT_TRUE(std::holds_alternative<Image3>(*r));
      const auto& im = std::get<Image3>(*r);
      EXPECT_EQ(im.dims, (IVec<3>{4, 3, 2}));
      EXPECT_TRUE(im.labels == c.expect);
    } else {
      ASSERT_TRUE(std::holds_alternative<Image2>(*r));
      const auto& im = std::get<Image2>(*r);
      EXPECT_EQ(im.dims, (IVec<2>{6, 4}));
      EXPECT_TRUE(im.labels == c.expect);
    }
  }
}

TEST(Formats, GeometryFromNrrd) {
  RawImageSpec spec;
  spec.type = RawType::u8;
  spec.dims = {3, 2, 2};
  spec.spacing = {0.25, 0.5, 2.5};
  spec.origin = {1.5, -2.5, 10};
  spec.direction = {0, 0, 1, 1, 0, 0, 0, 1, 0};
  std::vector<std::uint8_t> v(12, 3);
  const std::string path = tmp_path("geo.nrrd");
  ASSERT_TRUE(io::itk_write_raw(path, spec, v.data()).ok());
  auto r = read_label_image_3d(path);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->frame.spacing, (Vec<3>{0.25, 0.5, 2.5}));
  EXPECT_EQ(r->frame.origin, (Vec<3>{1.5, -2.5, 10}));
  EXPECT_EQ(r->frame.direction, (std::array<double, 9>{0, 0, 1, 1, 0, 0, 0, 1, 0}));
}

TEST(Formats, IntegerTypesOfEveryWidth) {
  const std::vector<std::int64_t> dims{3, 2, 2};
  auto check = [&](const std::string& name) {
    auto r = read_label_image_3d(tmp_path(name));
    ASSERT_TRUE(r.ok()) << name << ": " << r.error();
    EXPECT_EQ(r->labels[0], 0);
    EXPECT_EQ(r->labels[11], 11 * 5);
  };
  auto fill = [](auto& v) {
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::remove_reference_t<decltype(v[0])>>(i * 5);
  };
  std::vector<std::int8_t> a(12); fill(a); write_raw(tmp_path("i8.nrrd"), dims, a); check("i8.nrrd");
  std::vector<std::int16_t> b(12); fill(b); write_raw(tmp_path("i16.nrrd"), dims, b); check("i16.nrrd");
  std::vector<std::uint32_t> c(12); fill(c); write_raw(tmp_path("u32.nrrd"), dims, c); check("u32.nrrd");
  std::vector<std::int64_t> d(12); fill(d); write_raw(tmp_path("i64.nrrd"), dims, d); check("i64.nrrd");
  std::vector<std::uint64_t> e(12); fill(e); write_raw(tmp_path("u64.mha"), dims, e); check("u64.mha");
  std::vector<double> f(12); fill(f); write_raw(tmp_path("f64.nrrd"), dims, f); check("f64.nrrd");
}

TEST(Formats, IntegerValuedFloatIsAccepted) {
  std::vector<float> v{0, 1, 2, 65535, 7, 0, 3, 3, 9, 10, 11, 12};
  const std::string path = tmp_path("whole.nrrd");
  write_raw(path, {3, 2, 2}, v);
  auto r = read_label_image_3d(path);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->labels, (std::vector<Label>{0, 1, 2, 65535, 7, 0, 3, 3, 9, 10, 11, 12}));
  // Same through NIfTI (float32).
  const std::string nii = tmp_path("whole.nii.gz");
  write_raw(nii, {3, 2, 2}, v);
  auto r2 = read_label_image_3d(nii);
  ASSERT_TRUE(r2.ok()) << r2.error();
  EXPECT_EQ(r2->labels, r->labels);
}

TEST(Formats, GreyRgbPngIsAcceptedColourRgbIsNot) {
  std::vector<std::uint8_t> grey, colour, rgba;
  for (int i = 0; i < 6; ++i) {
    for (int c = 0; c < 3; ++c) grey.push_back(static_cast<std::uint8_t>(i * 7));
    for (int c = 0; c < 3; ++c) colour.push_back(static_cast<std::uint8_t>(i == 4 && c == 1 ? 99 : i));
    for (int c = 0; c < 3; ++c) rgba.push_back(static_cast<std::uint8_t>(i));
    rgba.push_back(255);
  }
  write_raw(tmp_path("grey.png"), {3, 2}, grey, RawPixel::rgb, 3);
  write_raw(tmp_path("colour.png"), {3, 2}, colour, RawPixel::rgb, 3);
  write_raw(tmp_path("rgba.png"), {3, 2}, rgba, RawPixel::rgba, 4);
  auto g = read_label_image(tmp_path("grey.png"));
  ASSERT_TRUE(g.ok()) << g.error();
  EXPECT_EQ(std::get<Image2>(*g).labels, (std::vector<Label>{0, 7, 14, 21, 28, 35}));
  auto a = read_label_image(tmp_path("rgba.png"));
  ASSERT_TRUE(a.ok()) << a.error();
  EXPECT_EQ(std::get<Image2>(*a).labels, (std::vector<Label>{0, 1, 2, 3, 4, 5}));
  const std::string e = error_of(read_label_image(tmp_path("colour.png")), tmp_path("colour.png"));
  EXPECT_NE(e.find("3 components per voxel"), std::string::npos) << e;
  EXPECT_NE(e.find("(1, 1)"), std::string::npos) << e;  // pixel 4 of a 3-wide image
  // Transparent pixels are not grey labels either.
  rgba[4 * 2 + 3] = 0;
  write_raw(tmp_path("clear.png"), {3, 2}, rgba, RawPixel::rgba, 4);
  EXPECT_READ_ERROR(tmp_path("clear.png"), "4 components per voxel");
}

TEST(Formats, PalettePngGivesIndices) {
  // 4 x 2 indexed PNG, palette of 3 colours (not grey), built by hand.
  auto be32 = [](std::uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                       static_cast<char>(v)};
  };
  auto chunk = [&](const std::string& type, const std::string& data) {
    const std::string td = type + data;
    const auto crc = crc32(0, reinterpret_cast<const Bytef*>(td.data()), static_cast<uInt>(td.size()));
    return be32(static_cast<std::uint32_t>(data.size())) + td + be32(static_cast<std::uint32_t>(crc));
  };
  const std::string rows = std::string("\0\0\1\2\1", 5) + std::string("\0\2\2\0\1", 5);
  std::vector<unsigned char> z(compressBound(static_cast<uLong>(rows.size())));
  uLongf zn = static_cast<uLongf>(z.size());
  ASSERT_EQ(compress(z.data(), &zn, reinterpret_cast<const Bytef*>(rows.data()), static_cast<uLong>(rows.size())), Z_OK);
  const std::string png = std::string("\x89PNG\r\n\x1a\n", 8) +
                          chunk("IHDR", be32(4) + be32(2) + std::string("\x08\x03\0\0\0", 5)) +
                          chunk("PLTE", std::string("\xff\0\0\0\xff\0\0\0\xff", 9)) +
                          chunk("IDAT", std::string(reinterpret_cast<const char*>(z.data()), zn)) + chunk("IEND", "");
  spit(tmp_path("indexed.png"), png);
  auto r = read_label_image(tmp_path("indexed.png"));
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(std::get<Image2>(*r).labels, (std::vector<Label>{0, 1, 2, 1, 2, 2, 0, 1}));
  // The same file with a damaged CRC is refused (ITK would let libpng abort()).
  std::string bad = png;
  bad[29] = static_cast<char>(bad[29] ^ 1);  // inside IHDR's CRC
  spit(tmp_path("crc.png"), bad);
  EXPECT_READ_ERROR(tmp_path("crc.png"), "corrupt PNG: CRC error in chunk IHDR");
  bad = png;
  bad[12] = 'i';  // "iHDR": ancillary, so IHDR is missing
  spit(tmp_path("noihdr.png"), bad);
  EXPECT_READ_ERROR(tmp_path("noihdr.png"), "corrupt PNG");
  spit(tmp_path("short.png"), png.substr(0, 40));
  EXPECT_READ_ERROR(tmp_path("short.png"), "corrupt PNG");
}

TEST(Formats, FourDimensionalNifti) {
  std::vector<std::uint8_t> v(4 * 3 * 2 * 3, 1);
  write_raw(tmp_path("t3.nii.gz"), {4, 3, 2, 3}, v);
  EXPECT_READ_ERROR(tmp_path("t3.nii.gz"), "4D");
  std::vector<std::uint8_t> w(4 * 3 * 2);
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = static_cast<std::uint8_t>(i);
  write_raw(tmp_path("t1.nii.gz"), {4, 3, 2, 1}, w);
  auto r = read_label_image(tmp_path("t1.nii.gz"));
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_TRUE(std::holds_alternative<Image3>(*r));
  const auto& im = std::get<Image3>(*r);
  EXPECT_EQ(im.dims, (IVec<3>{4, 3, 2}));
  EXPECT_EQ(im.labels, std::vector<Label>(w.begin(), w.end()));
  EXPECT_TRUE(im.frame.direction_is_identity());
  // A real 4th axis in NRRD too.
  write_raw(tmp_path("t2.nrrd"), {2, 2, 2, 2}, std::vector<std::uint8_t>(16, 0));
  EXPECT_READ_ERROR(tmp_path("t2.nrrd"), "4D");
}

// --------------------------------------------------------------- bad input --

TEST(BadInput, NonIntegerFloat) {
  std::vector<float> v{0, 1, 2, 3, 4, 0.5f, 6, 7, 8, 9, 10, 11};
  write_raw(tmp_path("half.nrrd"), {3, 2, 2}, v);
  EXPECT_READ_ERROR(tmp_path("half.nrrd"), "voxel (2, 1, 0) has value 0.5");
  std::vector<double> nan(12, 1.0);
  nan[11] = std::nan("");
  write_raw(tmp_path("nan.mha"), {3, 2, 2}, nan);
  EXPECT_READ_ERROR(tmp_path("nan.mha"), "voxel (2, 1, 1) has value nan");
  std::vector<float> big(12, 1.0f);
  big[1] = 65536.0f;
  write_raw(tmp_path("big.nii"), {3, 2, 2}, big);
  EXPECT_READ_ERROR(tmp_path("big.nii"), "has value 65536");
  std::vector<float> tiny(12, 1.0f);
  tiny[2] = 1.0000001f;
  write_raw(tmp_path("tiny.nrrd"), {3, 2, 2}, tiny);
  EXPECT_READ_ERROR(tmp_path("tiny.nrrd"), "has value 1.0000001");
}

TEST(BadInput, OutOfRangeIntegers) {
  std::vector<std::int16_t> v(12, 5);
  v[4] = -1;
  write_raw(tmp_path("neg.nrrd"), {3, 2, 2}, v);
  EXPECT_READ_ERROR(tmp_path("neg.nrrd"), "voxel (1, 1, 0) has value -1; labels must lie in 0..65535");
  write_raw(tmp_path("neg.nii.gz"), {3, 2, 2}, v);
  EXPECT_READ_ERROR(tmp_path("neg.nii.gz"), "has value -1");
  std::vector<std::uint32_t> w(12, 5);
  w[11] = 65536;
  write_raw(tmp_path("wide.mha"), {3, 2, 2}, w);
  EXPECT_READ_ERROR(tmp_path("wide.mha"), "voxel (2, 1, 1) has value 65536");
}

TEST(BadInput, VectorImages) {
  std::vector<std::uint8_t> v(3 * 12, 1);
  write_raw(tmp_path("vec.nrrd"), {3, 2, 2}, v, RawPixel::vector, 3);
  EXPECT_READ_ERROR(tmp_path("vec.nrrd"),
                    "image has 3 components per voxel (RGB/vector images are not label images)");
  write_raw(tmp_path("vec.nii.gz"), {3, 2, 2}, v, RawPixel::vector, 3);
  EXPECT_READ_ERROR(tmp_path("vec.nii.gz"), "3 components per voxel");
  std::vector<std::uint8_t> two(2 * 12, 1);
  write_raw(tmp_path("vec2.mha"), {3, 2, 2}, two, RawPixel::vector, 2);
  EXPECT_READ_ERROR(tmp_path("vec2.mha"), "2 components per voxel");
}

TEST(BadInput, HugeDimensionsFailFast) {
  const auto t0 = std::chrono::steady_clock::now();
  // NIfTI-1 sizes are int16: 32767^3 is the largest it can claim.
  auto nii = small_nifti(tmp_path("ok.nii"));
  for (int k = 1; k <= 3; ++k) set_nifti_dim(nii, k, 32767);
  spit(tmp_path("huge.nii"), nii);
  EXPECT_READ_ERROR(tmp_path("huge.nii"), "32767 x 32767 x 32767");
  spit_gz(tmp_path("huge.nii.gz"), nii);
  EXPECT_READ_ERROR(tmp_path("huge.nii.gz"), "exceeds the limit");
  // Text headers can claim anything.
  spit(tmp_path("huge.nrrd"),
       "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\n\n" + std::string(10, 'x'));
  EXPECT_READ_ERROR(tmp_path("huge.nrrd"), "100000 x 100000 x 100000");
  spit(tmp_path("huge.mha"), "ObjectType = Image\nNDims = 3\nDimSize = 100000 100000 100000\n"
                             "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + std::string(10, 'x'));
  EXPECT_READ_ERROR(tmp_path("huge.mha"), "100000 x 100000 x 100000");
  spit(tmp_path("huge.inr"), inr_file("XDIM=100000\nYDIM=100000\nZDIM=100000\nTYPE=unsigned fixed\n"
                                      "PIXSIZE=8 bits\nCPU=decm\n", "xx"));
  EXPECT_READ_ERROR(tmp_path("huge.inr"), "100000 x 100000 x 100000");
  spit_gz(tmp_path("huge.inr.gz"), slurp(tmp_path("huge.inr")));
  EXPECT_READ_ERROR(tmp_path("huge.inr.gz"), "exceeds the limit");
  // Below the voxel limit but far beyond the file: refused before allocating.
  set_nifti_dim(nii, 1, 1000);
  set_nifti_dim(nii, 2, 1000);
  set_nifti_dim(nii, 3, 1000);
  spit(tmp_path("large.nii"), nii);
  EXPECT_READ_ERROR(tmp_path("large.nii"), "truncated");
  spit(tmp_path("large.inr"), inr_file("XDIM=1000\nYDIM=1000\nZDIM=1000\nTYPE=unsigned fixed\n"
                                       "PIXSIZE=16 bits\nCPU=decm\n", "xx"));
  EXPECT_READ_ERROR(tmp_path("large.inr"), "truncated");
  spit_gz(tmp_path("large.inr.gz"), slurp(tmp_path("large.inr")));
  EXPECT_READ_ERROR(tmp_path("large.inr.gz"), "truncated");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 5.0);
}

TEST(BadInput, VoxelLimitOption) {
  const std::string path = tmp_path("limit.nii.gz");
  ASSERT_TRUE(write_label_image(sample3(false, false), path).ok());  // 140 voxels
  ImageReadOptions opt;
  opt.max_voxels = 139;
  const std::string e = error_of(read_label_image(path, opt), path);
  EXPECT_NE(e.find("limit of 139 voxels"), std::string::npos) << e;
  opt.max_voxels = 140;
  EXPECT_TRUE(read_label_image(path, opt).ok());
  const std::string inr = tmp_path("limit.inr");
  ASSERT_TRUE(write_label_image(sample3(false, false), inr).ok());
  opt.max_voxels = 139;
  EXPECT_FALSE(read_label_image(inr, opt).ok());
}

TEST(BadInput, TruncatedFiles) {
  Image3 im;
  im.dims = {40, 30, 20};
  im.labels.resize(24000);
  for (std::size_t i = 0; i < im.labels.size(); ++i) im.labels[i] = static_cast<Label>((i * 7919) % 300);
  for (const char* ext : {".nii", ".nii.gz", ".inr", ".inr.gz"}) {
    SCOPED_TRACE(ext);
    const std::string good = tmp_path(std::string("good") + ext);
    ASSERT_TRUE(write_label_image(im, good).ok());
    auto bytes = slurp(good);
    bytes.resize(bytes.size() / 2);
    const std::string cut = tmp_path(std::string("cut") + ext);
    spit(cut, bytes);
    auto r = read_label_image(cut);
    const std::string e = error_of(r, cut);
    EXPECT_TRUE(e.find("truncated") != std::string::npos || e.find("corrupt") != std::string::npos) << e;
  }
  // The ITK formats, compressed and not.
  std::vector<std::uint16_t> v(im.labels.begin(), im.labels.end());
  std::vector<std::uint8_t> v8(24000);
  for (std::size_t i = 0; i < v8.size(); ++i) v8[i] = static_cast<std::uint8_t>((i * 7919) % 251);
  for (const char* name : {"raw.nrrd", "zip.nrrd", "raw.mha", "zip.mha", "raw.tif", "zip.tif"}) {
    SCOPED_TRACE(name);
    const std::string good = tmp_path(std::string("good_") + name);
    write_raw(good, {40, 30, 20}, v, RawPixel::scalar, 1, name[0] == 'z');
    auto bytes = slurp(good);
    bytes.resize(bytes.size() * 2 / 3);
    const std::string cut = tmp_path(std::string("cut_") + name);
    spit(cut, bytes);
    error_of(read_label_image(cut), cut);
  }
  {
    const std::string good = tmp_path("good.png");
    write_raw(good, {200, 120}, v8);
    auto bytes = slurp(good);
    bytes.resize(bytes.size() * 2 / 3);
    spit(tmp_path("cut.png"), bytes);
    error_of(read_label_image(tmp_path("cut.png")), tmp_path("cut.png"));
  }
  // Cut inside the header.
  auto bytes = slurp(tmp_path("good.inr"));
  bytes.resize(100);
  spit(tmp_path("header.inr"), bytes);
  EXPECT_READ_ERROR(tmp_path("header.inr"), "##}");
  bytes = slurp(tmp_path("good.nii"));
  bytes.resize(200);
  spit(tmp_path("header.nii"), bytes);
  EXPECT_READ_ERROR(tmp_path("header.nii"), "NIfTI");
}

TEST(BadInput, GarbageAndUnknownFiles) {
  std::vector<unsigned char> junk(4000);
  for (std::size_t i = 0; i < junk.size(); ++i) junk[i] = static_cast<unsigned char>((i * 131 + 7) % 251);
  for (const char* name : {"junk.nii", "junk.nii.gz", "junk.nrrd", "junk.mha", "junk.png", "junk.tif", "junk.inr",
                           "junk.inr.gz", "junk.mhd", "junk.nhdr"}) {
    SCOPED_TRACE(name);
    spit(tmp_path(name), junk);
    error_of(read_label_image(tmp_path(name)), tmp_path(name));
  }
  EXPECT_READ_ERROR(tmp_path("junk.nii"), "not a valid NIfTI file");
  spit(tmp_path("empty.nii.gz"), std::vector<unsigned char>{});
  error_of(read_label_image(tmp_path("empty.nii.gz")), tmp_path("empty.nii.gz"));
  spit(tmp_path("empty.inr"), std::vector<unsigned char>{});
  error_of(read_label_image(tmp_path("empty.inr")), tmp_path("empty.inr"));
  spit(tmp_path("image.xyz"), junk);
  EXPECT_READ_ERROR(tmp_path("image.xyz"), "unknown image format '.xyz'; supported: NIfTI (.nii, .nii.gz)");
  spit(tmp_path("noext"), junk);
  EXPECT_READ_ERROR(tmp_path("noext"), "no file extension");
  EXPECT_READ_ERROR(tmp_path("missing.nii.gz"), "no such file");
  EXPECT_EQ(read_label_image(tmp_path("missing.nii.gz")).error(), tmp_path("missing.nii.gz") + ": no such file");
  EXPECT_EQ(read_label_image_3d(tmp_path("missing.inr")).error(), tmp_path("missing.inr") + ": no such file");
  fs::create_directories(tmp_path("folder.nii"));
  EXPECT_READ_ERROR(tmp_path("folder.nii"), "directory");
}

// ------------------------------------------- TIFF and MetaImage pre-checks --

namespace {

// One TIFF directory entry: `data` is the value's bytes (inline when 4 or
// fewer, else stored after the pixels), unless `offset` is given: then that
// offset is written as it is and nothing is stored.
struct TiffEntry {
  std::uint16_t tag, type;
  std::uint32_t count;
  std::string data;
  std::optional<std::uint32_t> offset{};
};

TiffEntry tiff_short(std::uint16_t tag, std::uint16_t v) { return {tag, 3, 1, std::string{char(v & 255), char(v >> 8)}}; }
TiffEntry tiff_long(std::uint16_t tag, std::uint32_t v) {
  std::string d(4, '\0');
  std::memcpy(d.data(), &v, 4);  // little endian, as on this machine (checked below)
  return {tag, 4, 1, d};
}
TiffEntry tiff_text(std::uint16_t tag, const std::string& text_with_nul) {
  return {tag, 2, static_cast<std::uint32_t>(text_with_nul.size()), text_with_nul};
}

// A little-endian TIFF with one page per element of `pages`: each 4 x 3
// 8-bit grey pixels (values 0..11, one strip) with that element's directory
// entries added; an entry with the tag of a standard one replaces it, and one
// of type 0 removes it.
std::vector<unsigned char> tiff_file(const std::vector<std::vector<TiffEntry>>& pages) {
  static_assert(std::endian::native == std::endian::little);
  std::vector<unsigned char> f = {'I', 'I', 42, 0, 8, 0, 0, 0};
  auto put = [&f](const void* p, std::size_t k) {
    const auto* b = static_cast<const unsigned char*>(p);
    f.insert(f.end(), b, b + k);
  };
  for (std::size_t page = 0; page < pages.size(); ++page) {
    std::vector<TiffEntry> e = {tiff_short(256, 4), tiff_short(257, 3), tiff_short(258, 8),
                                tiff_short(259, 1), tiff_short(262, 1), tiff_long(273, 0),
                                tiff_short(277, 1), tiff_short(278, 3), tiff_long(279, 12)};
    for (const TiffEntry& x : pages[page]) {
      std::erase_if(e, [&](const TiffEntry& d) { return d.tag == x.tag; });
      if (x.type != 0) e.push_back(x);
    }
    std::stable_sort(e.begin(), e.end(), [](const TiffEntry& a, const TiffEntry& b) { return a.tag < b.tag; });
    const auto start = static_cast<std::uint32_t>(f.size());
    const auto pixels = static_cast<std::uint32_t>(start + 2 + 12 * e.size() + 4);
    for (TiffEntry& t : e)
      if (t.tag == 273 && t.type == 4 && t.count == 1 && !t.offset) std::memcpy(t.data.data(), &pixels, 4);
    const auto count = static_cast<std::uint16_t>(e.size());
    put(&count, 2);
    std::string tail;  // out-of-line values, after the pixels
    for (const TiffEntry& t : e) {
      put(&t.tag, 2);
      put(&t.type, 2);
      put(&t.count, 4);
      std::array<unsigned char, 4> value{};
      if (t.offset) {
        std::memcpy(value.data(), &*t.offset, 4);
      } else if (t.data.size() <= 4) {
        std::memcpy(value.data(), t.data.data(), t.data.size());
      } else {
        const auto at = static_cast<std::uint32_t>(pixels + 12 + tail.size());
        std::memcpy(value.data(), &at, 4);
        tail += t.data;
      }
      put(value.data(), 4);
    }
    const auto next_at = f.size();
    const std::uint32_t none = 0;
    put(&none, 4);
    for (unsigned char v = 0; v < 12; ++v) f.push_back(v);
    put(tail.data(), tail.size());
    if (page + 1 < pages.size()) {
      const auto next = static_cast<std::uint32_t>(f.size());
      std::memcpy(f.data() + next_at, &next, 4);
    }
  }
  return f;
}

std::vector<unsigned char> tiny_tiff(const std::vector<TiffEntry>& extra) { return tiff_file({extra}); }

// Peak resident memory of this process so far, in MB.
double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // kB on Linux
}

}  // namespace

TEST(TiffPrecheck, TinyTiffWithTextTagsReads) {
  // The control for the cases below: the crafted file is a valid TIFF, and
  // text tags inline (4 bytes or fewer) and out of line pass the pre-check.
  const std::string path = tmp_path("tiny.tif");
  spit(path, tiny_tiff({tiff_text(269, "ab\0"s), tiff_text(270, "a label image\0"s),
                        tiff_text(306, "2026:12:15 12:00:00\0"s)}));
  auto r = read_label_image(path);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_TRUE(std::holds_alternative<Image2>(*r));
  const auto& im = std::get<Image2>(*r);
  EXPECT_EQ(im.dims, (IVec<2>{4, 3}));
  for (std::size_t i = 0; i < 12; ++i) EXPECT_EQ(im.labels[i], i);
}

TEST(TiffPrecheck, HugeTextTagBeyondTheFileIsRefusedWithoutAllocating) {
  // fuzz_image: a 230-byte TIFF whose DateTime claims 1667563535 characters
  // at an offset beyond the file; the pre-check allocated (and zeroed) that
  // much before noticing (1.9 GB of RSS and 23 s under ASan).
  // (Peak RSS only grows: ctest runs each test in a process of its own, so
  // `before` is that process's small baseline.)
  const double before = peak_rss_mb();
  for (const std::uint16_t tag : std::initializer_list<std::uint16_t>{306, 270, 29550}) {  // DateTime, ImageDescription, an unknown tag
    SCOPED_TRACE(tag);
    const std::string path = tmp_path("huge_text.tif");
    spit(path, tiny_tiff({{tag, 2, 1667563535u, {}, 0x6e696f6fu}}));
    EXPECT_READ_ERROR(path, fmt::format("text tag ({}) of 1667563535 bytes", tag));
    EXPECT_READ_ERROR(path, "beyond the end of the file");
  }
  EXPECT_LT(peak_rss_mb() - before, 200.0) << "the refusal allocated the declared size";
  // The boundary: a text value ending exactly at the end of the file is read;
  // one byte more is beyond it.
  auto file = tiny_tiff({tiff_text(270, "twelve chars\0"s)});
  spit(tmp_path("last.tif"), file);
  EXPECT_TRUE(read_label_image(tmp_path("last.tif")).ok());
  const std::uint32_t at = static_cast<std::uint32_t>(file.size() - 13);
  file = tiny_tiff({{270, 2, 14, {}, at}});
  file.resize(at + 13, 0);  // the same file size, 13 bytes of text but a count of 14
  spit(tmp_path("past.tif"), file);
  EXPECT_READ_ERROR(tmp_path("past.tif"), "text tag (270) of 14 bytes");
}

TEST(TiffPrecheck, EmptyTextTagIsRefused) {
  // fuzz_image (UBSan): a text tag of count 0 made the pre-check memcpy to
  // the null data() of an empty vector. Empty, it has no NUL: refused.
  const std::string path = tmp_path("empty_text.tif");
  spit(path, tiny_tiff({{270, 2, 0, {}, 0}}));
  EXPECT_READ_ERROR(path, "text tag (270) that is not NUL-terminated");
}

TEST(TiffPrecheck, DirectoryLongerThanTheFileIsRefused) {
  auto file = tiny_tiff({});
  file[8] = 0xff;  // 65535 entries in a file of 134 bytes
  file[9] = 0xff;
  spit(tmp_path("long_dir.tif"), file);
  EXPECT_READ_ERROR(tmp_path("long_dir.tif"), "TIFF page 1 directory is cut off");
}

TEST(TiffPrecheck, StackPagesMustBeLaidOutAsTheFirst) {
  // ITK 5.2 reads every page of a stack with the size and pixel format of
  // page 1, into a row buffer sized for the page: a narrower page is read past
  // (fuzz_image: a third page without ImageWidth, a heap overflow in
  // TIFFImageIO::ReadGenericImage); other differences read the page's data as
  // if it had page 1's format.
  const TiffEntry page_type = tiff_long(254, 2);  // FILETYPE_PAGE, as ITK writes stacks
  spit(tmp_path("stack.tif"), tiff_file({{page_type}, {page_type}, {page_type}}));
  auto r = read_label_image(tmp_path("stack.tif"));
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_TRUE(std::holds_alternative<Image3>(*r));
  const auto& im = std::get<Image3>(*r);
  EXPECT_EQ(im.dims, (IVec<3>{4, 3, 3}));
  for (std::size_t i = 0; i < 36; ++i) EXPECT_EQ(im.labels[i], i % 12);
  struct Case {
    const char* name;
    TiffEntry change;
  };
  for (const Case& c : {Case{"no width", {256, 0, 0, {}}}, Case{"narrower", tiff_short(256, 2)},
                        Case{"shorter", tiff_short(257, 2)}, Case{"16 bits", tiff_short(258, 16)},
                        Case{"2 samples", tiff_short(277, 2)}, Case{"photometric", tiff_short(262, 0)},
                        Case{"signed", tiff_short(339, 2)}}) {
    SCOPED_TRACE(c.name);
    std::string name = c.name;
    std::replace(name.begin(), name.end(), ' ', '_');
    const std::string path = tmp_path("stack_" + name + ".tif");
    spit(path, tiff_file({{page_type}, {page_type}, {page_type, c.change}}));
    EXPECT_READ_ERROR(path, "corrupt TIFF stack: page 3 (");
    EXPECT_READ_ERROR(path, "differs from page 1 (4 x 3, 1 sample(s) of 8 bits");
  }
}

TEST(TiffPrecheck, StackSlicesMustMatchThePagesItsReaderReads) {
  // ITK 5.2 counts the slices as the pages with SubFileType 0 (if any), and
  // reads page k into slice k for every page but reduced-resolution images
  // and masks, which it skips: other mixtures write past the slices.
  const TiffEntry full = tiff_long(254, 0), reduced = tiff_long(254, 1), mask = tiff_long(254, 4);
  spit(tmp_path("thumbnail_last.tif"), tiff_file({{full}, {full}, {reduced, tiff_short(256, 2)}}));
  auto r = read_label_image(tmp_path("thumbnail_last.tif"));  // skipped at the end: fine
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(std::get<Image3>(*r).dims, (IVec<3>{4, 3, 2}));
  spit(tmp_path("thumbnail_first.tif"), tiff_file({{reduced}, {full}, {full}}));
  EXPECT_READ_ERROR(tmp_path("thumbnail_first.tif"), "page 1 is a reduced-resolution image or a mask, before");
  spit(tmp_path("mask_between.tif"), tiff_file({{full}, {mask}, {full}}));
  EXPECT_READ_ERROR(tmp_path("mask_between.tif"), "page 2 is a reduced-resolution image or a mask, before");
  spit(tmp_path("unmarked.tif"), tiff_file({{full}, {}, {full}}));
  EXPECT_READ_ERROR(tmp_path("unmarked.tif"), "2 of its 3 pages are marked as full images (SubFileType 0), 1 are not");
  spit(tmp_path("all_unmarked.tif"), tiff_file({{}, {}}));  // no SubFileType at all: 2 slices
  r = read_label_image(tmp_path("all_unmarked.tif"));
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(std::get<Image3>(*r).dims, (IVec<3>{4, 3, 2}));
}

TEST(MetaImagePrecheck, CompressedDataFailingItsChecksumIsRefused) {
  // fuzz_image: a deflate stream that decodes to the whole image but fails
  // its Adler-32 check; MetaIO prints "Uncompress failed" and keeps the
  // corrupt voxels, so a label image would read with wrong labels.
  std::vector<std::uint16_t> v(6 * 5 * 4);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint16_t>((i * 37) % 11);
  const std::string good = tmp_path("zip_good.mha");
  write_raw(good, {6, 5, 4}, v, RawPixel::scalar, 1, true);
  auto r = read_label_image(good);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_TRUE(std::get<Image3>(*r).labels == std::vector<Label>(v.begin(), v.end()));
  auto bytes = slurp(good);
  ASSERT_GT(bytes.size(), 4u);
  bytes.back() ^= 0x01;  // the last byte of the stream's checksum (the data is LOCAL, at the end)
  spit(tmp_path("zip_bad_check.mha"), bytes);
  EXPECT_READ_ERROR(tmp_path("zip_bad_check.mha"), "corrupt compressed voxel data in the file: zlib: incorrect data check");
}

TEST(MetaImagePrecheck, EmptyDataFileNameIsRefused) {
  // fuzz_image: "ElementDataFile =\0\0OCAL" is an empty name for MetaIO,
  // which then opened the header's folder as the data file and allocated
  // tellg() of the failed stream, (size_t)-1 bytes ("out of memory"; a crash
  // under ASan).
  const std::string head = "ObjectType = Image\nNDims = 2\nDimSize = 4 3\nElementType = MET_UCHAR\n"
                           "CompressedData = True\nElementDataFile =";
  for (const std::string& tail : {"\0\0OCAL\n"s, "   \n"s, "\n"s}) {
    SCOPED_TRACE(tail.size());
    spit(tmp_path("no_data_file.mha"), head + tail + std::string(12, 'x'));
    EXPECT_READ_ERROR(tmp_path("no_data_file.mha"), "corrupt MetaImage header: ElementDataFile names no file");
  }
}

TEST(NiftiPrecheck, AbsurdSformEntryIsRefused) {
  // fuzz_image: a finite sform with entries near FLT_MAX; ITK 5.2 takes the
  // 4 x 4 sform apart with vnl_svd<float>, which then never returns (srow_x =
  // 4.7e27 0 0 1.7e38 is enough: above FLT_MAX / 2 its sums overflow).
  auto nii = small_nifti(tmp_path("sform_ok.nii"));  // sform_code 1
  std::int16_t sform_code;
  std::memcpy(&sform_code, nii.data() + 254, 2);
  ASSERT_GT(sform_code, 0);
  ASSERT_TRUE(read_label_image(tmp_path("sform_ok.nii")).ok());
  for (const float big : {1.7070940e38f, 3e38f, 1e31f}) {
    SCOPED_TRACE(big);
    auto bad = nii;
    const float row[4] = {4.7275372e27f, 0, 0, big};
    std::memcpy(bad.data() + 280, row, sizeof row);
    spit(tmp_path("sform_huge.nii"), bad);
    EXPECT_READ_ERROR(tmp_path("sform_huge.nii"),
                      fmt::format("corrupt NIfTI header: the sform (srow_x, srow_y, srow_z) has an absurd entry {:g} "
                                  "(beyond +-1e30)", big));
  }
}

TEST(MetaImagePrecheck, HeaderIsReadAsMetaIOReadsIt) {
  const std::string data(36, '\x01');
  auto mha = [&](const std::string& fields) {
    return "ObjectType = Image\n" + fields + "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + data;
  };
  // ':' separates a name from its value as '=' does.
  spit(tmp_path("colon.mha"), mha("NDims: 3\nDimSize: 4 3 3\n"));
  auto r = read_label_image(tmp_path("colon.mha"));
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(std::get<Image3>(*r).dims, (IVec<3>{4, 3, 3}));
  spit(tmp_path("colon_big.mha"), mha("NDims: 3\nDimSize: 400 300 300\n"));
  EXPECT_READ_ERROR(tmp_path("colon_big.mha"), "file is truncated: 400 x 300 x 300 voxels need 36000000 bytes");
  // fuzz_image (SIGFPE in MetaImage::ReadStream): MetaIO takes a line without
  // a separator for a name whose value is after the next '=', so the
  // ElementDataFile below it vanished and MetaIO read on, into fields the
  // pre-check had not seen.
  spit(tmp_path("no_separator.mha"), mha("NDims = 3\nDimSize = 4 3 3\nBinar.DataB\n"));
  EXPECT_READ_ERROR(tmp_path("no_separator.mha"), "corrupt MetaImage header: line 4 is not 'name = value'");
  spit(tmp_path("cr_in_name.mha"), mha("NDims = 3\nDim\rSize = 4 3 3\n"));
  EXPECT_READ_ERROR(tmp_path("cr_in_name.mha"), "corrupt MetaImage header: line 3 is not 'name = value'");
  spit(tmp_path("blank_lines.mha"), mha("\n  \t\nNDims = 3\r\nDimSize = 4 3 3\n"));  // skipped by MetaIO too
  EXPECT_TRUE(read_label_image(tmp_path("blank_lines.mha")).ok());
  // MetaIO reads NDims sizes, from the next lines if need be; and a second
  // NDims changes what it reads after the first.
  spit(tmp_path("short_dims.mha"), mha("NDims = 3\nDimSize = 4 3\n"));
  EXPECT_READ_ERROR(tmp_path("short_dims.mha"), "DimSize has 2 sizes for NDims = 3");
  spit(tmp_path("ndims_twice.mha"), mha("NDims = 3\nDimSize = 4 3 3\nNDims = 4\n"));
  EXPECT_READ_ERROR(tmp_path("ndims_twice.mha"), "corrupt MetaImage header: NDims is given twice");
}

TEST(MetaImagePrecheck, TextValuesLongerThanMetaIOBuffersAreRefused) {
  // MetaIO strcpy()s text values into 255-byte buffers: a Comment, Name or
  // ObjectType of 255 characters made glibc abort the process.
  const std::string data(36, '\x01');
  auto mha = [&](const std::string& field) {
    return "ObjectType = Image\nNDims = 3\nDimSize = 4 3 3\nElementType = MET_UCHAR\n" + field +
           "\nElementDataFile = LOCAL\n" + data;
  };
  for (const char* name : {"Comment", "Name", "ObjectSubType"}) {
    SCOPED_TRACE(name);
    spit(tmp_path("text254.mha"), mha(std::string(name) + " = " + std::string(254, 'x')));
    EXPECT_TRUE(read_label_image(tmp_path("text254.mha")).ok());
    spit(tmp_path("text255.mha"), mha(std::string(name) + " = " + std::string(255, 'x')));
    EXPECT_READ_ERROR(tmp_path("text255.mha"), "the text on line 5 is longer than MetaIO takes (254 characters)");
  }
  // Numbers may be longer: MetaIO parses them.
  std::string matrix = "TransformMatrix =";
  for (int k = 0; k < 9; ++k) matrix += k % 4 == 0 ? " 1.0000000000000000000000000000" : " 0.0000000000000000000000000000";
  ASSERT_GT(matrix.size(), 255u);
  spit(tmp_path("long_matrix.mha"), mha(matrix));
  auto r = read_label_image(tmp_path("long_matrix.mha"));
  EXPECT_TRUE(r.ok()) << r.error();
}

TEST(BadInput, ZeroDimension) {
  auto nii = small_nifti(tmp_path("ok.nii"));
  set_nifti_dim(nii, 2, 0);
  spit(tmp_path("zero.nii"), nii);
  error_of(read_label_image(tmp_path("zero.nii")), tmp_path("zero.nii"));
  spit(tmp_path("zero.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 3 0 2\nencoding: raw\n\n");
  error_of(read_label_image(tmp_path("zero.nrrd")), tmp_path("zero.nrrd"));
  spit(tmp_path("zero.mha"), "ObjectType = Image\nNDims = 3\nDimSize = 3 0 2\n"
                             "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n");
  error_of(read_label_image(tmp_path("zero.mha")), tmp_path("zero.mha"));
  spit(tmp_path("zero.inr"), inr_file("XDIM=3\nYDIM=0\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\n", ""));
  EXPECT_READ_ERROR(tmp_path("zero.inr"), "size 0 along axis y");
}

TEST(BadInput, BadSpacing) {
  spit(tmp_path("flat.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nspacings: 1 0 1\n"
                              "encoding: raw\n\n" + std::string(8, '\1'));
  error_of(read_label_image(tmp_path("flat.nrrd")), tmp_path("flat.nrrd"));
  spit(tmp_path("flat.inr"), inr_file("XDIM=2\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\nVY=0\n",
                                      std::string(8, '\1')));
  EXPECT_READ_ERROR(tmp_path("flat.inr"), "spacing 0 along axis 1");
  spit(tmp_path("nan.inr"), inr_file("XDIM=2\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\nVY=nan\n",
                                     std::string(8, '\1')));
  EXPECT_READ_ERROR(tmp_path("nan.inr"), "VY is not a finite number");
}

// --------------------------------------------------------------------- INR --

TEST(Inr, HeaderVariants) {
  // Big endian signed 16 bit, short (unpadded) header, origin in XO..ZO.
  std::string be;
  for (int v : {0, 1, 300, 2, 3, 4, 5, 6}) {
    be += static_cast<char>((v >> 8) & 0xff);
    be += static_cast<char>(v & 0xff);
  }
  spit(tmp_path("be.inr"), inr_file("XDIM=2\nYDIM=2\nZDIM=2\nVDIM=1\nTYPE=signed fixed\nPIXSIZE=16 bits\n"
                                    "SCALE=2**0\nCPU=sun\nVX=0.5\nVY=2\nVZ=3\nXO=1.5\nYO=-2\nZO=4\n#note\n",
                                    be, false));
  auto r = read_label_image_3d(tmp_path("be.inr"));
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->labels, (std::vector<Label>{0, 1, 300, 2, 3, 4, 5, 6}));
  EXPECT_EQ(r->frame.spacing, (Vec<3>{0.5, 2, 3}));
  EXPECT_EQ(r->frame.origin, (Vec<3>{1.5, -2, 4}));
  // TX..TZ (CGAL's offset) take precedence over XO..ZO; ZDIM defaults to 1.
  std::string f32;
  for (float v : {1.0f, 2.0f, 3.0f, 4.0f}) f32.append(reinterpret_cast<const char*>(&v), 4);
  spit_gz(tmp_path("f.inr.gz"),
          [&] {
            const std::string s = inr_file("XDIM=2\nYDIM=2\nTYPE=float\nPIXSIZE=32 bits\nCPU=pc\nXO=9\nTX=1\nTY=2\n", f32);
            return std::vector<unsigned char>(s.begin(), s.end());
          }());
  auto f = read_label_image_3d(tmp_path("f.inr.gz"));
  ASSERT_TRUE(f.ok()) << f.error();
  EXPECT_EQ(f->dims, (IVec<3>{2, 2, 1}));
  EXPECT_EQ(f->labels, (std::vector<Label>{1, 2, 3, 4}));
  EXPECT_EQ(f->frame.origin, (Vec<3>{1, 2, 0}));
  // 64-bit unsigned, little endian.
  std::string u64;
  for (std::uint64_t v : {7ull, 65535ull}) u64.append(reinterpret_cast<const char*>(&v), 8);
  spit(tmp_path("u64.inr"), inr_file("XDIM=2\nYDIM=1\nZDIM=1\nTYPE=unsigned fixed\nPIXSIZE=64 bits\nCPU=alpha\n", u64));
  auto g = read_label_image_3d(tmp_path("u64.inr"));
  ASSERT_TRUE(g.ok()) << g.error();
  EXPECT_EQ(g->labels, (std::vector<Label>{7, 65535}));
}

TEST(Inr, HeaderErrors) {
  const std::string base = "XDIM=2\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\n";
  const std::string data(8, '\1');
  auto check = [&](const std::string& name, const std::string& file, const std::string& fragment) {
    spit(tmp_path(name), file);
    EXPECT_READ_ERROR(tmp_path(name), fragment);
  };
  check("vdim.inr", inr_file(base + "VDIM=3\n", std::string(24, '\1')), "3 components per voxel");
  check("noend.inr", "#INRIMAGE-4#{\n" + base + std::string(300, '\n'), "not terminated by a '##}' line");
  check("noend2.inr", "#INRIMAGE-4#{\n" + base + std::string(70000, '\n') + "##}\n", "no '##}' end line");
  check("magic.inr", "#INRIMAGE-3#{\n" + base + "##}\n", "not an INR image");
  check("type.inr", inr_file("XDIM=2\nYDIM=2\nZDIM=2\nTYPE=complex\nPIXSIZE=8 bits\n", data), "unknown TYPE");
  check("pix.inr", inr_file("XDIM=2\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=12 bits\n", data), "12 bits");
  check("cpu.inr", inr_file("XDIM=2\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=16 bits\nCPU=vax\n", data),
        "unknown CPU");
  check("nocpu.inr", inr_file("XDIM=2\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=16 bits\n", data), "lacks CPU");
  check("nodim.inr", inr_file("XDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", data), "lacks XDIM or YDIM");
  check("baddim.inr", inr_file("XDIM=2x\nYDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", data),
        "XDIM is not an integer");
  check("negdim.inr", inr_file("XDIM=-2\nYDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", data), "size -2");
  check("float16.inr", inr_file("XDIM=2\nYDIM=2\nTYPE=float\nPIXSIZE=16 bits\nCPU=decm\n", data),
        "float voxels of 16 bits");
  std::string neg(8, '\1');
  neg[6] = static_cast<char>(-3);
  check("neg.inr", inr_file("XDIM=2\nYDIM=2\nZDIM=2\nTYPE=signed fixed\nPIXSIZE=8 bits\n", neg),
        "voxel (0, 1, 1) has value -3");
  std::string half;
  for (float v : {1.0f, 2.5f}) half.append(reinterpret_cast<const char*>(&v), 4);
  check("half.inr", inr_file("XDIM=2\nYDIM=1\nTYPE=float\nPIXSIZE=32 bits\nCPU=decm\n", half),
        "voxel (1, 0, 0) has value 2.5");
}
