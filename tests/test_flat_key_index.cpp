// util::FlatKeyIndex: lookups agree with std::map through growth and clear().
// util::FirstAppearance: the numbers of one serial pass, whatever the chunks.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "util/first_appearance.hpp"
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

TEST(FirstAppearance, NumbersAsOneSerialPassWhateverTheChunksAndBatches) {
  // Keys with many repeats near each other and some far apart (as the fill's
  // points: shared by neighbouring tetrahedra, and across chunk ends), in
  // batches, through chunks and waves of several sizes: every item's number
  // and every new number's first item are those of one pass in order.
  std::mt19937_64 rng(7);
  for (const auto& [chunk, wave] : {std::pair<std::size_t, std::size_t>{1, 1}, {7, 3}, {64, 2}, {1000, 8}, {65536, 8}}) {
    hord::util::FirstAppearance numbering(chunk, wave);
    FlatKeyIndex serial;
    std::size_t count = 0;
    for (int batch = 0; batch < 4; ++batch) {
      const std::size_t n = 1 + static_cast<std::size_t>(rng() % 20000);
      std::vector<std::uint64_t> keys(n);
      for (std::size_t i = 0; i < n; ++i)
        keys[i] = rng() % 4 == 0 ? rng() % 100000 : (i / 5) + static_cast<std::uint64_t>(batch) * 3000 + rng() % 7;
      std::vector<std::int32_t> want(n);
      std::vector<std::size_t> want_fresh;
      for (std::size_t i = 0; i < n; ++i) {
        bool added = false;
        want[i] = serial.find_or_add(keys[i], static_cast<std::int32_t>(count), added);
        if (added) ++count, want_fresh.push_back(i);
      }
      std::vector<std::int32_t> got(n, -7);
      std::vector<std::size_t> fresh{12345};  // appended to
      numbering.number(n, [&](std::size_t i) { return keys[i]; }, [&](std::size_t i) -> std::int32_t& { return got[i]; }, fresh);
      ASSERT_EQ(fresh.front(), 12345u);
      fresh.erase(fresh.begin());
      EXPECT_EQ(got, want) << "chunk " << chunk << " wave " << wave << " batch " << batch;
      EXPECT_EQ(fresh, want_fresh) << "chunk " << chunk << " wave " << wave << " batch " << batch;
      EXPECT_EQ(numbering.size(), count);
    }
  }
}
