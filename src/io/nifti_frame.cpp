// NIfTI-1 qform and sform, read from the header bytes (ITK keeps only the one
// it chose). Formulas as in NIfTI-1's nifti1.h and niftilib's
// nifti_quatern_to_mat44.
#include "hord/nifti_frame.hpp"

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

namespace hord {

namespace {

constexpr std::size_t kHeaderSize = 348;

template <class T>
T get(const unsigned char* p, bool swap) {
  std::array<unsigned char, sizeof(T)> b;
  std::memcpy(b.data(), p, sizeof(T));
  if (swap) std::reverse(b.begin(), b.end());
  T v;
  std::memcpy(&v, b.data(), sizeof(T));
  return v;
}

// The quaternion form: rotation from (b, c, d), columns scaled by the voxel
// sizes, the third by qfac (pixdim[0], the handedness), then the offset.
NiftiAffine qform_affine(double b, double c, double d, const std::array<double, 3>& offset,
                         std::array<double, 3> size, double qfac) {
  double a = 1.0 - (b * b + c * c + d * d);
  if (a < 1e-7) {  // not a unit quaternion: niftilib normalises (b, c, d) and takes a = 0
    const double n = 1.0 / std::sqrt(b * b + c * c + d * d);
    b *= n, c *= n, d *= n;
    a = 0.0;
  } else {
    a = std::sqrt(a);
  }
  for (double& s : size) s = s > 0 ? s : 1.0;
  size[2] *= qfac < 0 ? -1.0 : 1.0;
  const double r[3][3] = {{a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)},
                          {2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b)},
                          {2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b}};
  NiftiAffine m{};
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) m[row * 4 + col] = r[row][col] * size[col];
    m[row * 4 + 3] = offset[row];
  }
  return m;
}

std::array<double, 3> apply(const NiftiAffine& m, const std::array<double, 3>& i) {
  std::array<double, 3> w{};
  for (int r = 0; r < 3; ++r) w[r] = m[r * 4] * i[0] + m[r * 4 + 1] * i[1] + m[r * 4 + 2] * i[2] + m[r * 4 + 3];
  return w;
}

template <class F>
double max_over_corners(const std::array<std::int64_t, 3>& dims, F&& dist) {
  double worst = 0;
  for (int corner = 0; corner < 8; ++corner) {
    std::array<double, 3> i{};
    for (int a = 0; a < 3; ++a) i[a] = (corner >> a & 1) ? static_cast<double>(dims[a] - 1) : 0.0;
    worst = std::max(worst, dist(i));
  }
  return worst;
}

double distance(const std::array<double, 3>& p, const std::array<double, 3>& q) {
  return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
}

struct GzFile {
  gzFile f = nullptr;
  ~GzFile() {
    if (f) gzclose(f);
  }
};

}  // namespace

double NiftiTransforms::corner_distance_mm() const {
  if (!both_set()) return 0;
  return max_over_corners(dims, [&](const std::array<double, 3>& i) { return distance(apply(qform, i), apply(sform, i)); });
}

bool NiftiTransforms::disagree() const {
  if (!both_set()) return false;
  double voxel = 1e300;
  for (int c = 0; c < 3; ++c) {
    const double len = std::sqrt(qform[c] * qform[c] + qform[4 + c] * qform[4 + c] + qform[8 + c] * qform[8 + c]);
    voxel = std::min(voxel, len);
  }
  return corner_distance_mm() > 1e-3 * voxel;
}

Result<std::optional<NiftiTransforms>> read_nifti_transforms(const std::string& path) {
  GzFile in;
  in.f = gzopen(path.c_str(), "rb");  // reads plain files too
  if (!in.f) return Error{fmt::format("{}: cannot open: {}", path, std::strerror(errno))};
  std::array<unsigned char, kHeaderSize> h{};
  if (gzread(in.f, h.data(), static_cast<unsigned>(h.size())) != static_cast<int>(h.size()))
    return std::optional<NiftiTransforms>{};
  const bool swap = get<std::int32_t>(h.data(), false) != static_cast<std::int32_t>(kHeaderSize);
  if (swap && get<std::int32_t>(h.data(), true) != static_cast<std::int32_t>(kHeaderSize))
    return std::optional<NiftiTransforms>{};
  if (std::memcmp(h.data() + 344, "n+1\0", 4) != 0) return std::optional<NiftiTransforms>{};

  NiftiTransforms t;
  const auto ndim = get<std::int16_t>(h.data() + 40, swap);
  for (int a = 0; a < 3; ++a) {
    const auto d = a < ndim ? get<std::int16_t>(h.data() + 42 + 2 * a, swap) : std::int16_t(1);
    t.dims[a] = std::max<std::int64_t>(1, d);
  }
  const auto pixdim = [&](int k) { return static_cast<double>(get<float>(h.data() + 76 + 4 * k, swap)); };
  t.qform_code = std::max<int>(0, get<std::int16_t>(h.data() + 252, swap));
  t.sform_code = std::max<int>(0, get<std::int16_t>(h.data() + 254, swap));
  const auto f = [&](std::size_t at) { return static_cast<double>(get<float>(h.data() + at, swap)); };
  t.qform = qform_affine(f(256), f(260), f(264), {f(268), f(272), f(276)}, {pixdim(1), pixdim(2), pixdim(3)}, pixdim(0));
  for (int k = 0; k < 12; ++k) t.sform[static_cast<std::size_t>(k)] = f(280 + 4 * static_cast<std::size_t>(k));
  return std::optional<NiftiTransforms>{t};
}

Result<Frame<3>> frame_of_nifti_affine(const NiftiAffine& m) {
  Frame<3> f;
  std::array<std::array<double, 3>, 3> col{};
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) col[c][r] = m[r * 4 + c];
    const double len = std::sqrt(col[c][0] * col[c][0] + col[c][1] * col[c][1] + col[c][2] * col[c][2]);
    if (!(len > 0) || !std::isfinite(len)) return Error{"the transform is singular (a zero axis)"};
    f.spacing[c] = len;
    for (double& v : col[c]) v /= len;
  }
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) {
      const double dot = col[a][0] * col[b][0] + col[a][1] * col[b][1] + col[a][2] * col[b][2];
      if (std::abs(dot) > 1e-4)
        return Error{fmt::format("the transform has a shear (index axes {} and {} are not perpendicular); hord's frames "
                                 "are rigid", a, b)};
    }
  // RAS (NIfTI) -> LPS (ITK): x and y negated.
  const double flip[3] = {-1.0, -1.0, 1.0};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      const double v = flip[r] * col[c][r];
      f.direction[r * 3 + c] = v == 0 ? 0.0 : v;
    }
    const double o = flip[r] * m[r * 4 + 3];
    f.origin[r] = o == 0 ? 0.0 : o;
  }
  return f;
}

double corner_distance(const Frame<3>& a, const Frame<3>& b, const std::array<std::int64_t, 3>& dims) {
  return max_over_corners(dims, [&](const std::array<double, 3>& i) { return distance(a.to_world(i), b.to_world(i)); });
}

std::string nifti_affine_text(const NiftiAffine& affine) {
  NiftiAffine m = affine;
  for (double& v : m) v = v == 0 ? 0.0 : v;  // no "-0"
  return fmt::format("origin ({:g}, {:g}, {:g}) mm, index axes ({:g}, {:g}, {:g}) ({:g}, {:g}, {:g}) ({:g}, {:g}, {:g}) (RAS)",
                     m[3], m[7], m[11], m[0], m[4], m[8], m[1], m[5], m[9], m[2], m[6], m[10]);
}

const char* nifti_xform_name(int code) {
  switch (code) {
    case 0: return "unset";
    case 1: return "scanner";
    case 2: return "aligned";
    case 3: return "talairach";
    case 4: return "mni_152";
    case 5: return "template";
    default: return "unknown";
  }
}

}  // namespace hord
