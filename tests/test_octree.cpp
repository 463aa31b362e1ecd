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

namespace {
// The balance by brute force: every leaf probed every round until no leaf
// has a touching neighbour two or more levels coarser.
template <int D>
LinearTree<D> naive_balance(LinearTree<D> t) {
  while (true) {
    std::vector<char> split(t.size(), 0);
    bool any = false;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const auto a = t.anchor(i);
      const std::int32_t s = t.leaf_size(i);
      for (int c = 0; c < (D == 3 ? 27 : 9); ++c) {
        Point<D> p{};
        int r = c;
        for (int ax = 0; ax < D; ++ax, r /= 3) p[ax] = r % 3 == 0 ? a[ax] - 1 : (r % 3 == 1 ? a[ax] : a[ax] + s);
        if (!t.inside_root(p)) continue;
        const auto j = t.find(p);
        if (t.levels[j] > t.levels[i] + 1) split[j] = 1, any = true;
      }
    }
    if (!any) return t;
    t = split_leaves(t, split);
  }
}
}  // namespace

TEST(Octree, IncrementalBalanceEqualsTheBruteForceOne) {
  // Random deep splits (leaves three or more levels finer than their
  // neighbours, so a violation survives one split), balanced in full and after
  // further splits: the same trees as probing every leaf every round, and the
  // fresh flags mark exactly the leaves that are new.
  std::mt19937 rng(9);
  for (int trial = 0; trial < 12; ++trial) {
    auto t = make_root<3>(6);
    auto q = make_root<2>(7);
    for (int round = 0; round < 7; ++round) {
      std::vector<char> split(t.size()), split2(q.size());
      for (auto& s : split) s = std::uniform_int_distribution<int>(0, 12)(rng) == 0;
      for (auto& s : split2) s = std::uniform_int_distribution<int>(0, 8)(rng) == 0;
      split[t.find({std::int32_t(rng() % 64), std::int32_t(rng() % 64), std::int32_t(rng() % 64)})] = 1;
      t = split_leaves(t, split);
      q = split_leaves(q, split2);
    }
    auto b = t;
    balance(b);
    EXPECT_EQ(b.keys, naive_balance(t).keys);
    EXPECT_EQ(b.levels, naive_balance(t).levels);
    auto b2 = q;
    balance(b2);
    EXPECT_EQ(b2.keys, naive_balance(q).keys);
    EXPECT_EQ(b2.levels, naive_balance(q).levels);
    // Split some leaves of the balanced tree deeply, then balance incrementally.
    std::vector<char> fresh;
    auto c = b;
    for (int deep = 0; deep < 3; ++deep) {
      std::vector<char> split(c.size(), 0);
      split[c.find({std::int32_t(rng() % 64), std::int32_t(rng() % 64), std::int32_t(rng() % 64)})] = 1;
      c = split_leaves(c, split);
    }
    fresh.assign(c.size(), 1);  // the leaves not in b
    for (auto k : kept_leaves(b, c))
      if (k >= 0) fresh[static_cast<std::size_t>(k)] = 0;
    const auto unbalanced = c;
    balance_after_split(c, fresh);
    const auto expect = naive_balance(unbalanced);
    EXPECT_EQ(c.keys, expect.keys);
    EXPECT_EQ(c.levels, expect.levels);
    const auto kept = kept_leaves(b, c);
    std::vector<char> is_old(c.size(), 0);
    for (auto k : kept)
      if (k >= 0) is_old[static_cast<std::size_t>(k)] = 1;
    for (std::size_t i = 0; i < c.size(); ++i) EXPECT_EQ(fresh[i] != 0, !is_old[i]) << i;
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
