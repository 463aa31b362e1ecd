// Per-vertex (or per-cell) lists of ints (incident tetrahedra, certificates,
// octree leaves) in chunked pools: no allocation per list, and storage never
// moves, so lists of disjoint key sets may be edited from different threads at
// once (the parallel decimation edits only keys inside its block's region). A
// list that outgrows its slot moves to a slot of the next power of two, from
// the editing thread's free slots of that size or its current chunk; its
// contents and their order depend only on the sequence of edits of that list,
// never on which thread made them.
#pragma once
#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

namespace hord::decimate {

class VertexLists {
 public:
  VertexLists() = default;
  VertexLists(const VertexLists&) = delete;
  VertexLists& operator=(const VertexLists&) = delete;

  void init(std::size_t n) {
    slot_.assign(n, Slot{nullptr, 0, 0});
    chunks_.clear();
    chunk_ints_ = 0;
    for (auto& c : cursor_) c = {};
  }
  // n lists with room for exactly sizes[v] entries each, in one block (no
  // doubling while they are first filled).
  void init(const std::vector<std::int32_t>& sizes) {
    init(sizes.size());
    std::size_t total = 0;
    for (auto c : sizes) total += static_cast<std::size_t>(c);
    if (total == 0) return;
    auto chunk = std::make_unique<std::int32_t[]>(total);
    std::int32_t* p = chunk.get();
    for (std::size_t v = 0; v < sizes.size(); ++v) {
      slot_[v] = Slot{p, 0, sizes[v]};
      p += sizes[v];
    }
    chunks_.push_back(std::move(chunk));
    chunk_ints_ += total;
  }
  std::size_t keys() const { return slot_.size(); }
  std::size_t size(std::size_t v) const { return static_cast<std::size_t>(slot_[v].size); }
  const std::int32_t* begin(std::size_t v) const { return slot_[v].data; }
  const std::int32_t* end(std::size_t v) const { return slot_[v].data + slot_[v].size; }
  void add(std::size_t v, std::int32_t x) {
    auto& s = slot_[v];
    if (s.size == s.cap) {
      // The next power of two (twice the capacity once it is one): slots of
      // one class are interchangeable, so given-up slots serve other lists.
      const std::int32_t cap = std::max(4, static_cast<std::int32_t>(std::bit_ceil(static_cast<std::uint32_t>(s.cap) + 1)));
      std::int32_t* fresh = allocate(cap);
      std::copy(s.data, s.data + s.size, fresh);
      release(s.data, s.cap);
      s.data = fresh;
      s.cap = cap;
    }
    s.data[s.size++] = x;
  }
  void remove(std::size_t v, std::int32_t x) {
    auto& s = slot_[v];
    for (std::int32_t k = 0; k < s.size; ++k)
      if (s.data[k] == x) {
        s.data[k] = s.data[s.size - 1];
        --s.size;
        return;
      }
  }
  // Removes the n entries at `at` (a record of n ints), moving the list's
  // last n entries there.
  void erase_record(std::size_t v, std::size_t at, std::int32_t n) {
    auto& s = slot_[v];
    s.size -= n;
    std::copy(s.data + s.size, s.data + s.size + n, s.data + at);
  }
  // Empties v's list and gives its slot up (a collapsed vertex's lists are
  // not used again; a list refilled gets a slot of the size it needs).
  void clear(std::size_t v) {
    auto& s = slot_[v];
    release(s.data, s.cap);
    s = Slot{nullptr, 0, 0};
  }
  // Bytes held by the pool (for the cost model).
  std::size_t bytes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return slot_.size() * sizeof(Slot) + chunk_ints_ * sizeof(std::int32_t);
  }

 private:
  static constexpr std::size_t kChunk = std::size_t(1) << 20;  // ints per chunk (4 MB)
  struct Slot {
    std::int32_t* data;
    std::int32_t size, cap;
  };
  // Slots given up by lists that grew, per thread and power-of-two class: a
  // slot of capacity >= 2^k serves a request of 2^k (requests are powers of
  // two, from 4). Only the thread that edited the list held it, and nothing
  // points into it any more, so that thread may hand it out again.
  static constexpr int kClasses = 31;
  struct Cursor {
    std::int32_t* next = nullptr;
    std::size_t left = 0;
    std::array<std::vector<std::int32_t*>, kClasses> free;
  };
  static int class_of(std::int32_t cap) { return static_cast<int>(std::bit_width(static_cast<std::uint32_t>(cap) | 1u)) - 1; }  // floor(log2), 0 for 0
  void release(std::int32_t* p, std::int32_t cap) {
    if (!p || cap < 4) return;
    cursor_.local().free[static_cast<std::size_t>(class_of(cap))].push_back(p);
  }
  std::int32_t* allocate(std::int32_t n) {
    Cursor& c = cursor_.local();
    auto& reuse = c.free[static_cast<std::size_t>(class_of(n))];
    if (!reuse.empty()) {
      std::int32_t* p = reuse.back();
      reuse.pop_back();
      return p;
    }
    if (c.left < static_cast<std::size_t>(n)) {
      const std::size_t len = std::max(kChunk, static_cast<std::size_t>(n));
      auto chunk = std::make_unique<std::int32_t[]>(len);
      c.next = chunk.get();
      c.left = len;
      std::lock_guard<std::mutex> lock(mutex_);
      chunks_.push_back(std::move(chunk));
      chunk_ints_ += len;
    }
    std::int32_t* p = c.next;
    c.next += n;
    c.left -= static_cast<std::size_t>(n);
    return p;
  }
  std::vector<Slot> slot_;
  std::vector<std::unique_ptr<std::int32_t[]>> chunks_;
  std::size_t chunk_ints_ = 0;
  tbb::enumerable_thread_specific<Cursor> cursor_;
  mutable std::mutex mutex_;
};

}  // namespace hord::decimate
