// Numbers the distinct keys of a sequence (given in batches) in order of first
// appearance, in parallel, with the result of one pass over a FlatKeyIndex:
// an item gets the number of distinct keys whose first appearance precedes
// its key's.
//
// A batch is cut into chunks. In waves of a few chunks, each chunk lists its
// distinct keys in order of first appearance (in parallel, each in a small
// table of its own), then the wave's chunks, in order, give their new keys
// numbers (serial, but over each chunk's distinct keys only: the fill's
// 14.4 M vertex references on aal hold about 1.1 M of them), then the items
// take those numbers (in parallel). A key new in chunk c first appears there,
// at its place in c's list, so the numbers are the one pass's. The fill's and
// the surface's point numbering was that one serial pass.
#pragma once
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "util/flat_key_index.hpp"

namespace hord::util {

class FirstAppearance {
 public:
  explicit FirstAppearance(std::size_t chunk = 65536, std::size_t wave = 8) : chunk_(std::max<std::size_t>(1, chunk)), wave_(std::max<std::size_t>(1, wave)) {}

  // Numbers the next batch's n items: id_at(i) (an std::int32_t&) gets item
  // i's number, and serves as scratch until then. Appends to `fresh`, per new
  // number in order, the item (of this batch) where its key first appears.
  // key_of(i) must never be FlatKeyIndex::kEmpty.
  template <class KeyOf, class IdAt>
  void number(std::size_t n, KeyOf&& key_of, IdAt&& id_at, std::vector<std::size_t>& fresh) {
    const std::size_t chunks = (n + chunk_ - 1) / chunk_;
    if (local_.size() < std::min(wave_, chunks)) local_.resize(std::min(wave_, chunks));
    for (std::size_t c0 = 0; c0 < chunks; c0 += wave_) {
      const std::size_t c1 = std::min(chunks, c0 + wave_);
      // Local numbers, written into ids.
      tbb::parallel_for(c0, c1, [&](std::size_t c) {
        Local& l = local_[c - c0];
        l.index.clear();
        l.firsts.clear();
        for (std::size_t i = c * chunk_; i < std::min(n, (c + 1) * chunk_); ++i) {
          bool added = false;
          id_at(i) = l.index.find_or_add(key_of(i), static_cast<std::int32_t>(l.firsts.size()), added);
          if (added) l.firsts.push_back(i);
        }
      });
      // The chunks' keys numbered, chunk by chunk.
      for (std::size_t c = c0; c < c1; ++c) {
        Local& l = local_[c - c0];
        l.to_global.resize(l.firsts.size());
        for (std::size_t k = 0; k < l.firsts.size(); ++k) {
          bool added = false;
          l.to_global[k] = global_.find_or_add(key_of(l.firsts[k]), static_cast<std::int32_t>(count_), added);
          if (added) ++count_, fresh.push_back(l.firsts[k]);
        }
      }
      tbb::parallel_for(c0, c1, [&](std::size_t c) {
        const Local& l = local_[c - c0];
        for (std::size_t i = c * chunk_; i < std::min(n, (c + 1) * chunk_); ++i) {
          std::int32_t& id = id_at(i);
          id = l.to_global[static_cast<std::size_t>(id)];
        }
      });
    }
  }
  std::size_t size() const { return count_; }  // numbers given so far
  void reserve(std::size_t keys) { global_.reserve(keys); }

 private:
  struct Local {
    FlatKeyIndex index{1024};
    std::vector<std::size_t> firsts;  // per local number: its first item
    std::vector<std::int32_t> to_global;
  };
  std::size_t chunk_, wave_;
  FlatKeyIndex global_;
  std::size_t count_ = 0;
  std::vector<Local> local_;
};

}  // namespace hord::util
