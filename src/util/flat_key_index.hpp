// A map from 64-bit keys to 32-bit values in flat arrays: open addressing
// with linear probing, grown at half load. One probe sequence per lookup and
// no node per key, where std::unordered_map costs an allocation per key and a
// pointer chase per lookup (the fill's point index, the analysis' edge index).
// Keys must not be kEmpty (all bits set).
#pragma once
#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

namespace hord::util {

class FlatKeyIndex {
 public:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);

  // `min_capacity` (a power of two) is the table's first size: small for a
  // scratch index cleared and refilled many times (clear() touches every slot).
  FlatKeyIndex() = default;
  explicit FlatKeyIndex(std::size_t min_capacity) : min_capacity_(min_capacity) {}

  void reserve(std::size_t n) {
    while (2 * n > keys_.size()) grow();
  }
  // The value of key, or `fresh` (stored now) if the key is new; `added` says which.
  std::int32_t find_or_add(std::uint64_t key, std::int32_t fresh, bool& added) {
    if (2 * (size_ + 1) > keys_.size()) grow();
    std::size_t h = slot(key);
    while (keys_[h] != kEmpty) {
      if (keys_[h] == key) {
        added = false;
        return values_[h];
      }
      h = (h + 1) & (keys_.size() - 1);
    }
    keys_[h] = key, values_[h] = fresh, ++size_;
    added = true;
    return fresh;
  }
  // The value of key, or -1.
  std::int32_t find(std::uint64_t key) const {
    if (keys_.empty()) return -1;
    for (std::size_t h = slot(key);; h = (h + 1) & (keys_.size() - 1)) {
      if (keys_[h] == key) return values_[h];
      if (keys_[h] == kEmpty) return -1;
    }
  }
  // Empties the index, keeping its capacity.
  void clear() {
    if (size_ == 0) return;
    std::fill(keys_.begin(), keys_.end(), kEmpty);
    size_ = 0;
  }
  std::size_t size() const { return size_; }
  std::size_t bytes() const { return keys_.capacity() * sizeof(std::uint64_t) + values_.capacity() * sizeof(std::int32_t); }

 private:
  std::size_t slot(std::uint64_t k) const { return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> shift_); }
  void grow() {
    std::vector<std::uint64_t> keys = std::move(keys_);
    std::vector<std::int32_t> values = std::move(values_);
    const std::size_t cap = std::max<std::size_t>(min_capacity_, 2 * keys.size());
    keys_.assign(cap, kEmpty);
    values_.assign(cap, 0);
    shift_ = 64 - std::countr_zero(cap);
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == kEmpty) continue;
      std::size_t h = slot(keys[i]);
      while (keys_[h] != kEmpty) h = (h + 1) & (cap - 1);
      keys_[h] = keys[i], values_[h] = values[i];
    }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::int32_t> values_;
  std::size_t min_capacity_ = 1024;
  std::size_t size_ = 0;
  int shift_ = 64;
};

}  // namespace hord::util
