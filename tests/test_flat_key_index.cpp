// util::FlatKeyIndex: lookups agree with std::map through growth and clear().
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "util/flat_key_index.hpp"

using hord::util::FlatKeyIndex;

TEST(FlatKeyIndex, AgreesWithAMapThroughGrowthAndClear) {
  // A small scratch index (as faces_of uses), filled, checked, cleared and
  // refilled many times, some fills far past its first capacity.
  std::mt19937_64 rng(3);
  FlatKeyIndex index(64);
  for (int round = 0; round < 50; ++round) {
    index.clear();
    EXPECT_EQ(index.size(), 0u);
    std::map<std::uint64_t, std::int32_t> ref;
    const int n = round % 10 == 9 ? 3000 : 1 + static_cast<int>(rng() % 120);
    for (int k = 0; k < n; ++k) {
      const std::uint64_t key = rng() % 500 + (round % 2 ? (std::uint64_t(1) << 40) : 0);
      bool added = false;
      const std::int32_t v = index.find_or_add(key, k, added);
      const auto [it, fresh] = ref.emplace(key, k);
      EXPECT_EQ(added, fresh);
      EXPECT_EQ(v, it->second);
    }
    EXPECT_EQ(index.size(), ref.size());
    for (std::uint64_t key = 0; key < 500; ++key) {
      const std::uint64_t k = key + (round % 2 ? (std::uint64_t(1) << 40) : 0);
      const auto it = ref.find(k);
      EXPECT_EQ(index.find(k), it == ref.end() ? -1 : it->second);
      EXPECT_EQ(index.find(k ^ (std::uint64_t(1) << 40)), -1);  // the other rounds' keys are gone
    }
  }
}
