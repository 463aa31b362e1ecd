// Per-vertex lists of ints (incident cells, certificates) in one flat pool: no
// allocation per vertex; a list that outgrows its slot moves to the end of the
// pool with twice the capacity.
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

namespace hord::decimate {

class VertexLists {
 public:
  void init(std::size_t n) { slot_.assign(n, {0, 0, 0}); }
  std::size_t size(std::size_t v) const { return static_cast<std::size_t>(slot_[v].size); }
  const std::int32_t* begin(std::size_t v) const { return data_.data() + slot_[v].start; }
  const std::int32_t* end(std::size_t v) const { return begin(v) + slot_[v].size; }
  void add(std::size_t v, std::int32_t x) {
    auto& s = slot_[v];
    if (s.size == s.cap) {
      const std::int32_t cap = std::max(4, 2 * s.cap);
      const std::int64_t start = static_cast<std::int64_t>(data_.size());
      data_.resize(data_.size() + static_cast<std::size_t>(cap));
      std::copy(data_.begin() + s.start, data_.begin() + s.start + s.size, data_.begin() + start);
      s.start = start;
      s.cap = cap;
    }
    data_[static_cast<std::size_t>(s.start + s.size++)] = x;
  }
  void remove(std::size_t v, std::int32_t x) {
    auto& s = slot_[v];
    for (std::int32_t k = 0; k < s.size; ++k)
      if (data_[static_cast<std::size_t>(s.start + k)] == x) {
        data_[static_cast<std::size_t>(s.start + k)] = data_[static_cast<std::size_t>(s.start + s.size - 1)];
        --s.size;
        return;
      }
  }
  void clear(std::size_t v) { slot_[v].size = 0; }

 private:
  struct Slot {
    std::int64_t start;
    std::int32_t size, cap;
  };
  std::vector<Slot> slot_;
  std::vector<std::int32_t> data_;
};

}  // namespace hord::decimate
