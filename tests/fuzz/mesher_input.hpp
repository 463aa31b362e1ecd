// Decoding fuzz bytes into a small label image and mesher options, for the
// property fuzzers of make_mesh (fuzz_mesher3d.cpp, fuzz_mesher2d.cpp).
//
//   byte 0..D-1  size per axis, 1 + b % max_size
//   byte D       labels: 1 + b % 6 distinct values 0..k-1
//   D bytes      spacing per axis, 0.25 * (1 + b % 16)
//   byte         direction: b % 4 = identity, rotation, signed permutation
//                (mirror), rotation then mirror; 3 more bytes give the angles
//                (and the permutation)
//   byte         angle bound: 1 + 18.47 * (b / 255) degrees, b >= 250: 19.47
//   byte         H: {0, 0.5, 1, 1.5, 2, 3, 0.25, 4}[b % 8]; bit 3 H in mm,
//                bit 4 no decimation, bit 5 keep background, bit 6 background
//                is label 1 instead of 0, bit 7 h(I,M) != h(M,I) (h_mi = 2 H + 0.5)
//   the rest     one byte per voxel, label = b % k (zeros when it runs out)
#pragma once
#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "fuzz_common.hpp"
#include "hord/mesher.hpp"

namespace hord::fuzz {

template <int D>
struct MesherCase {
  LabelImage<D> image;
  MeshOptions options;
  std::string describe() const {
    std::string s = fmt::format("{}D image", D);
    for (int a = 0; a < D; ++a) s += fmt::format("{}{}", a ? " x " : " ", image.dims[a]);
    s += " spacing";
    for (int a = 0; a < D; ++a) s += fmt::format(" {:g}", image.frame.spacing[a]);
    s += " direction";
    for (double v : image.frame.direction) s += fmt::format(" {:.6g}", v);
    s += fmt::format("; angle {:g} h_im {:g} h_mi {:g}{}{}{} background {}", options.angle, options.h_im, options.h_mi,
                     options.mm ? " mm" : "", options.decimate ? "" : " no-decimate",
                     options.keep_background ? " keep-background" : "", options.background);
    return s;
  }
};

// Rotation matrices (row-major; columns are the index axes' world directions).
inline std::array<double, 4> rotation2(double a) { return {std::cos(a), -std::sin(a), std::sin(a), std::cos(a)}; }
inline std::array<double, 9> rotation3(double a, double b, double c) {
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b), cc = std::cos(c),
               sc = std::sin(c);
  // Rz(a) Ry(b) Rx(c)
  return {ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc,
          sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc,
          -sb,     cb * sc,                cb * cc};
}

template <int D>
MesherCase<D> decode_mesher_case(const std::uint8_t* data, std::size_t size, int max_size) {
  Bytes in(data, size);
  MesherCase<D> c;
  auto& im = c.image;
  for (int a = 0; a < D; ++a) im.dims[a] = 1 + in.byte() % max_size;
  const int k = 1 + in.byte() % 6;
  for (int a = 0; a < D; ++a) im.frame.spacing[a] = 0.25 * (1 + in.byte() % 16);
  const int kind = in.byte() % 4;
  const std::uint8_t r0 = in.byte(), r1 = in.byte(), r2 = in.byte();
  constexpr double kTurn = 6.283185307179586 / 256;
  std::array<double, D * D> m{};
  if constexpr (D == 2) {
    m = (kind == 1 || kind == 3) ? rotation2(r0 * kTurn) : std::array<double, 4>{1, 0, 0, 1};
  } else {
    m = (kind == 1 || kind == 3) ? rotation3(r0 * kTurn, r1 * kTurn, r2 * kTurn)
                                 : std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1};
  }
  if (kind >= 2) {
    // Permute the columns (which index axis points where) and flip one.
    std::array<int, D> perm{};
    for (int a = 0; a < D; ++a) perm[a] = a;
    for (int a = D - 1; a > 0; --a) std::swap(perm[a], perm[(r1 >> a) % (a + 1)]);
    const int flip = r2 % D;
    std::array<double, D * D> p{};
    for (int col = 0; col < D; ++col)
      for (int row = 0; row < D; ++row)
        p[row * D + col] = m[row * D + perm[col]] * (col == flip ? -1.0 : 1.0);
    m = p;
  }
  im.frame.direction = m;
  im.frame.origin = {};
  for (int a = 0; a < D; ++a) im.frame.origin[a] = 0.5 * a - 1.0;

  const std::uint8_t ab = in.byte();
  c.options.angle = ab >= 250 ? 19.47 : 1.0 + 18.47 * (ab / 255.0);
  const std::uint8_t hb = in.byte();
  static constexpr double kH[] = {0, 0.5, 1, 1.5, 2, 3, 0.25, 4};
  const double h = kH[hb % 8];
  c.options.h_im = h;
  c.options.h_mi = (hb & 128) ? 2 * h + 0.5 : h;
  c.options.mm = hb & 8;
  c.options.decimate = !(hb & 16);
  c.options.keep_background = hb & 32;
  c.options.background = (hb & 64) ? 1 : 0;
  c.options.verify = true;

  im.labels.resize(static_cast<std::size_t>(im.size()));
  for (auto& l : im.labels) l = static_cast<Label>(in.byte() % k);
  return c;
}

// make_mesh must succeed (unless the image holds only background) and its
// verification (hord check in process) must pass. A Hausdorff bound below
// what the lattice can reach on non-integer spacing ratios is refused with the
// smallest bound that works ("use --hausdorff X or more", X in the options'
// units: isotropic voxels, or world units with --mm): then X must be above
// the bound refused, and meshing with X must succeed and pass.
template <int D>
void require_mesh_guarantees(const MesherCase<D>& c, bool may_raise_bound = true) {
  const auto r = make_mesh(c.image, c.options);
  if (!r) {
    const std::string& e = r.error();
    if (e.find("holds only background") != std::string::npos) return;
    const auto use = e.find("use --hausdorff ");
    if (may_raise_bound && e.find("cannot be met against the native voxels") != std::string::npos &&
        use != std::string::npos) {
      const double x = std::stod(e.substr(use + 16));  // in the options' units (world units with --mm)
      require(x > std::min(c.options.h_im, c.options.h_mi), "refused a bound at or above the one it suggests",
              e + " [" + c.describe() + "]");
      MesherCase<D> raised = c;
      raised.options.h_im = std::max(c.options.h_im, x);
      raised.options.h_mi = std::max(c.options.h_mi, x);
      return require_mesh_guarantees(raised, false);
    }
    die("make_mesh failed", e + " [" + c.describe() + "]");
  }
  require(r->verification.has_value(), "no verification report", c.describe());
  const CheckReport& v = *r->verification;
  if (!v.passed()) {
    std::string why;
    for (const auto& f : v.failures) why += f + "; ";
    die("guarantee failed", why + "[" + c.describe() + "]");
  }
  require(!r->mesh.cells.empty(), "empty mesh of an image with material", c.describe());
}

}  // namespace hord::fuzz
