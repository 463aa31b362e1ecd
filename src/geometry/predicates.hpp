// Sign-critical predicates, all in one place.
//
// Lattice points are integer coordinates (hord keeps mesh vertices on a lattice
// of 1/2^k voxel); on them orientation is exact with 128-bit integers as long as
// |coordinate| < 2^40 (differences < 2^41, products < 2^124), and is computed
// in 64 bits when the differences are small enough for that to be exact.
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace hord::geom {

using I3 = std::array<std::int64_t, 3>;
using I2 = std::array<std::int64_t, 2>;
__extension__ using i128 = __int128;  // GCC/Clang extension, exact 128-bit products

inline int sign(i128 x) { return (x > 0) - (x < 0); }

// orient2d in 128 bits whatever the coordinates (below 2^40).
inline int orient2d_wide(const I2& a, const I2& b, const I2& c) {
  const i128 d = i128(b[0] - a[0]) * (c[1] - a[1]) - i128(b[1] - a[1]) * (c[0] - a[0]);
  return sign(d);
}

// Sign of det[b-a, c-a] (positive: a, b, c counterclockwise). In 64 bits
// when every difference is at most 2^30 in magnitude (products at most 2^60),
// as on every lattice hord meshes; else in 128.
inline int orient2d(const I2& a, const I2& b, const I2& c) {
  const std::int64_t ux = b[0] - a[0], uy = b[1] - a[1], vx = c[0] - a[0], vy = c[1] - a[1];
  constexpr std::uint64_t kSmall = std::uint64_t(1) << 30;
  auto small = [](std::int64_t x) { return static_cast<std::uint64_t>(x) + kSmall < 2 * kSmall; };  // -2^30 <= x < 2^30
  if (small(ux) && small(uy) && small(vx) && small(vy)) {
    const std::int64_t d = ux * vy - uy * vx;
    return (d > 0) - (d < 0);
  }
  return orient2d_wide(a, b, c);
}

// det[b-a, c-a, d-a] exactly (positive: d on the side of (b-a)x(c-a)).
inline i128 orient3d_value(const I3& a, const I3& b, const I3& c, const I3& d) {
  const i128 ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const i128 vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const i128 wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  return ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
}
// Its sign. In 64 bits when every difference is at most 2^20 in magnitude
// (each term at most 2^61, the sum below 2^63), as on every lattice hord
// meshes (half voxels of a root below 2^19 voxels); else in 128. The two
// agree: tests/test_predicates.cpp.
inline int orient3d(const I3& a, const I3& b, const I3& c, const I3& d) {
  const std::int64_t ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const std::int64_t vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const std::int64_t wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  constexpr std::uint64_t kSmall = std::uint64_t(1) << 20;
  auto small = [](std::int64_t x) { return static_cast<std::uint64_t>(x) + kSmall < 2 * kSmall; };  // -2^20 <= x < 2^20
  if (small(ux) && small(uy) && small(uz) && small(vx) && small(vy) && small(vz) && small(wx) && small(wy) && small(wz)) {
    const std::int64_t det = ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
    return (det > 0) - (det < 0);
  }
  return sign(orient3d_value(a, b, c, d));
}

// Floating-point orientation with a forward error bound (Shewchuk's static
// filter constant for orient3d, applied to the permanent). Returns +1/-1 when
// the sign is certain, 0 when |det| is within rounding error (treated as
// degenerate by callers that cannot do better).
inline int orient3d_filtered(const std::array<double, 3>& a, const std::array<double, 3>& b,
                             const std::array<double, 3>& c, const std::array<double, 3>& d, double* det_out = nullptr) {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  const double m1 = vy * wz - vz * wy, m2 = vx * wz - vz * wx, m3 = vx * wy - vy * wx;
  const double det = ux * m1 - uy * m2 + uz * m3;
  const double perm = std::abs(ux) * (std::abs(vy * wz) + std::abs(vz * wy)) +
                      std::abs(uy) * (std::abs(vx * wz) + std::abs(vz * wx)) +
                      std::abs(uz) * (std::abs(vx * wy) + std::abs(vy * wx));
  if (det_out) *det_out = det;
  constexpr double eps = std::numeric_limits<double>::epsilon() / 2;
  const double bound = (7.0 * eps + 56.0 * eps * eps) * perm;  // o3derrboundA, plus the differences' rounding
  if (det > bound) return 1;
  if (det < -bound) return -1;
  return 0;
}

inline int orient2d_filtered(const std::array<double, 2>& a, const std::array<double, 2>& b,
                             const std::array<double, 2>& c, double* det_out = nullptr) {
  const double l = (b[0] - a[0]) * (c[1] - a[1]), r = (b[1] - a[1]) * (c[0] - a[0]);
  const double det = l - r;
  if (det_out) *det_out = det;
  constexpr double eps = std::numeric_limits<double>::epsilon() / 2;
  const double bound = (3.0 * eps + 16.0 * eps * eps) * (std::abs(l) + std::abs(r));
  if (det > bound) return 1;
  if (det < -bound) return -1;
  return 0;
}

}  // namespace hord::geom
