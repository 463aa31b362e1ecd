// The linear octree: Morton keys, splitting, 2:1 balance across faces, edges
// and corners, point location.
#include <gtest/gtest.h>

#include <random>

#include "octree/linear_tree.hpp"

using namespace hord::octree;

TEST(Octree, MortonRoundTrip) {
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> u(0, (1 << 20) - 1);
  for (int i = 0; i < 10000; ++i) {
    Point<3> p{u(rng), u(rng), u(rng)};
    EXPECT_EQ(demorton<3>(morton<3>(p)), p);
    Point<2> q{u(rng), u(rng)};
    EXPECT_EQ(demorton<2>(morton<2>(q)), q);
  }
}

TEST(Octree, RandomSplitsStayCompleteAndBalance) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    auto t = make_root<3>(6);
    for (int round = 0; round < 6; ++round) {
      std::vector<char> split(t.size());
      for (auto& s : split) s = std::uniform_int_distribution<int>(0, 9)(rng) == 0;
      // Refine one deep spot hard to force ripples.
      split[t.find({7, 33, 50})] = 1;
      t = split_leaves(t, split);
    }
    balance(t);
    EXPECT_TRUE(is_balanced(t));
    // Leaves tile the root: volumes add up, and every voxel finds the leaf containing it.
    std::uint64_t vol = 0;
    for (std::size_t i = 0; i < t.size(); ++i) vol += std::uint64_t(1) << (3 * t.levels[i]);
    EXPECT_EQ(vol, std::uint64_t(1) << 18);
    std::uniform_int_distribution<int> u(0, 63);
    for (int k = 0; k < 2000; ++k) {
      Point<3> p{u(rng), u(rng), u(rng)};
      const auto i = t.find(p);
      const auto a = t.anchor(i);
      for (int ax = 0; ax < 3; ++ax) {
        EXPECT_LE(a[ax], p[ax]);
        EXPECT_LT(p[ax], a[ax] + t.leaf_size(i));
      }
      EXPECT_EQ(t.find_near(p, static_cast<std::size_t>(k) % t.size()), i);
    }
  }
}
