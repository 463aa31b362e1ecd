// The orientation predicates' 64-bit fast paths against their 128-bit
// arithmetic: random points at every scale up to the header's 2^40, with
// differences on both sides of the fast paths' limits, and degenerate
// (coplanar, collinear) configurations, where the sign is 0.
#include <gtest/gtest.h>

#include <random>

#include "geometry/predicates.hpp"

namespace hord {
namespace {

using geom::I2;
using geom::I3;
using geom::i128;

int sign128(i128 x) { return (x > 0) - (x < 0); }

TEST(Predicates, Orient3dFastPathAgreesWith128Bits) {
  std::mt19937_64 rng(7);
  int zero = 0, small_cases = 0;
  for (int scale : {1, 4, 10, 19, 20, 21, 30, 39}) {
    const std::int64_t r = std::int64_t(1) << scale;
    std::uniform_int_distribution<std::int64_t> at(-r, r - 1);
    for (int k = 0; k < 20000; ++k) {
      std::array<I3, 4> p;
      for (auto& q : p) q = {at(rng), at(rng), at(rng)};
      if (k % 4 == 1) p[3] = {p[0][0] + p[1][0] - p[2][0], p[0][1] + p[1][1] - p[2][1], p[0][2] + p[1][2] - p[2][2]};  // coplanar
      if (k % 4 == 2) p[3] = {2 * p[1][0] - p[0][0], 2 * p[1][1] - p[0][1], 2 * p[1][2] - p[0][2]};  // on the line a b
      const int want = sign128(geom::orient3d_value(p[0], p[1], p[2], p[3]));
      ASSERT_EQ(geom::orient3d(p[0], p[1], p[2], p[3]), want) << "scale " << scale << " case " << k;
      zero += want == 0;
      small_cases += scale < 20;
    }
  }
  EXPECT_GT(zero, 10000);
  EXPECT_GT(small_cases, 50000);
}

TEST(Predicates, Orient3dAtTheFastPathLimit) {
  // Differences of exactly 2^20 - 1 take the 64-bit path at its largest
  // terms, 2^20 the 128-bit one: both exact.
  const std::int64_t m = (std::int64_t(1) << 20) - 1;
  for (std::int64_t e : {m, m + 1}) {
    const I3 a{0, 0, 0}, b{e, -e, e}, c{-e, -e, e}, d{e, e, -e + 1};
    const int want = sign128(geom::orient3d_value(a, b, c, d));
    EXPECT_EQ(geom::orient3d(a, b, c, d), want) << e;
    EXPECT_EQ(geom::orient3d(a, c, b, d), -want) << e;
    EXPECT_NE(want, 0);
  }
}

TEST(Predicates, Orient2dFastPathAgreesWith128Bits) {
  std::mt19937_64 rng(9);
  int zero = 0;
  for (int scale : {1, 10, 29, 30, 31, 32, 39}) {
    const std::int64_t r = std::int64_t(1) << scale;
    std::uniform_int_distribution<std::int64_t> at(-r, r - 1);
    for (int k = 0; k < 20000; ++k) {
      std::array<I2, 3> p;
      for (auto& q : p) q = {at(rng), at(rng)};
      if (k % 3 == 1) p[2] = {2 * p[1][0] - p[0][0], 2 * p[1][1] - p[0][1]};  // collinear
      const int want = geom::orient2d_wide(p[0], p[1], p[2]);
      ASSERT_EQ(geom::orient2d(p[0], p[1], p[2]), want) << "scale " << scale << " case " << k;
      zero += want == 0;
    }
  }
  EXPECT_GT(zero, 30000);
}

TEST(Predicates, Orient2dAtTheFastPathLimit) {
  // Differences of -2^30 and 2^30 - 1 take the 64-bit path, 2^30 the 128-bit one.
  for (std::int64_t e : {(std::int64_t(1) << 30) - 1, std::int64_t(1) << 30, (std::int64_t(1) << 30) + 1}) {
    const I2 a{0, 0}, b{-e, e - 1}, c{e - 1, -e}, d{-e, -e}, f{e, e};
    EXPECT_EQ(geom::orient2d(a, b, c), geom::orient2d_wide(a, b, c)) << e;
    EXPECT_EQ(geom::orient2d(a, c, b), -geom::orient2d_wide(a, b, c)) << e;
    EXPECT_EQ(geom::orient2d(a, b, c), 1) << e;  // e^2 - (e - 1)^2 = 2e - 1
    EXPECT_EQ(geom::orient2d(a, d, f), 0) << e;  // collinear through a
  }
}

}  // namespace
}  // namespace hord
