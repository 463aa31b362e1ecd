// pixel_invariants against the general complex_invariants<4> on the same
// pixels as quads: every 3×3 grid of two groups and holes, and random larger
// grids of several groups (rings, pinches at a corner, speckle).
#include <gtest/gtest.h>

#include <random>

#include "check/complex_invariants.hpp"
#include "check/pixel_invariants.hpp"

using namespace hord;
using namespace hord::detail;

namespace {
std::vector<ComplexInvariants> by_quads(const std::vector<std::int32_t>& group, std::int32_t nu, std::int32_t nv, std::int32_t ng) {
  std::vector<GroupedCell<4>> cells;
  const std::int64_t n1 = nu + 1;
  for (std::int32_t v = 0; v < nv; ++v)
    for (std::int32_t u = 0; u < nu; ++u) {
      const std::int32_t g = group[static_cast<std::size_t>(u + nu * v)];
      if (g >= 0) cells.push_back({g, {u + n1 * v, (u + 1) + n1 * v, (u + 1) + n1 * (v + 1), u + n1 * (v + 1)}});
    }
  return complex_invariants<4>(std::move(cells), ng);
}
}  // namespace

TEST(PixelInvariants, EveryThreeByThreeGridOfTwoGroups) {
  std::vector<std::int32_t> g(9);
  int nontrivial = 0;
  for (int code = 0; code < 19683; ++code) {  // 3^9: hole, group 0, group 1 per pixel
    int c = code;
    for (auto& x : g) x = c % 3 - 1, c /= 3;
    const auto fast = pixel_invariants(g, 3, 3, 2);
    ASSERT_EQ(fast, by_quads(g, 3, 3, 2)) << "grid " << code;
    for (const auto& o : fast) nontrivial += o.components() > 1 || (o.components() == 1 && o.euler[0] != 1);
  }
  EXPECT_GT(nontrivial, 1000);  // rings (χ 0) and several components are among them
}

TEST(PixelInvariants, RandomGridsOfSeveralGroups) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 400; ++trial) {
    const std::int32_t nu = 1 + static_cast<std::int32_t>(rng() % 17), nv = 1 + static_cast<std::int32_t>(rng() % 13);
    const std::int32_t ng = 1 + static_cast<std::int32_t>(rng() % 4);
    const int holes = static_cast<int>(rng() % 4);  // from none to most pixels empty
    std::vector<std::int32_t> g(static_cast<std::size_t>(nu * nv));
    for (auto& x : g) x = static_cast<int>(rng() % 4) < holes ? -1 : static_cast<std::int32_t>(rng() % static_cast<unsigned>(ng));
    ASSERT_EQ(pixel_invariants(g, nu, nv, ng), by_quads(g, nu, nv, ng)) << "trial " << trial;
  }
}

TEST(PixelInvariants, AnnulusAndCornerPinch) {
  // A 4×4 ring of group 0 around a hole: one component, χ = 0. Two pixels of
  // group 1 meeting at a corner only: one component, χ = 1 (V 7, E 8, F 2).
  std::vector<std::int32_t> g(16, 0);
  g[5] = g[6] = g[9] = g[10] = -1;
  auto r = pixel_invariants(g, 4, 4, 1);
  EXPECT_EQ(r[0].euler, std::vector<std::int64_t>{0});
  std::vector<std::int32_t> h = {1, -1, -1, 1};
  r = pixel_invariants(h, 2, 2, 2);
  EXPECT_EQ(r[0].components(), 0);
  EXPECT_EQ(r[1].euler, std::vector<std::int64_t>{1});
}
