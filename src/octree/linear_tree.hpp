// A linear octree (D = 3) or quadtree (D = 2): the leaves as a sorted array of
// Morton keys and levels, no pointers. A leaf of level l is a cube of 2^l
// voxels per side whose anchor (lowest corner, in voxels relative to the root's
// corner) is a multiple of 2^l. This maps directly onto a distributed forest
// (p4est): a contiguous key range per process.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "octree/morton.hpp"

namespace hord::octree {

template <int D>
using Point = std::array<std::int32_t, D>;

template <int D>
struct LinearTree {
  int root_level = 0;                 // root cube of 2^root_level voxels per side
  std::vector<std::uint64_t> keys;    // Morton key of each leaf's anchor, ascending
  std::vector<std::uint8_t> levels;   // level of each leaf

  std::size_t size() const { return keys.size(); }
  std::int32_t root_size() const { return std::int32_t(1) << root_level; }
  Point<D> anchor(std::size_t i) const { return demorton<D>(keys[i]); }
  std::int32_t leaf_size(std::size_t i) const { return std::int32_t(1) << levels[i]; }
  bool inside_root(const Point<D>& p) const {
    for (int a = 0; a < D; ++a)
      if (p[a] < 0 || p[a] >= root_size()) return false;
    return true;
  }
  // Index of the leaf containing voxel p (p inside the root).
  std::size_t find(const Point<D>& p) const;
  // Leaf containing voxel p, or -1 outside the root.
  std::int64_t find_or_none(const Point<D>& p) const {
    return inside_root(p) ? static_cast<std::int64_t>(find(p)) : -1;
  }
  // The same, searching outwards from leaf `hint` (fast for neighbours, which
  // are mostly close in Morton order).
  std::size_t find_near(const Point<D>& p, std::size_t hint) const;
  std::int64_t find_near_or_none(const Point<D>& p, std::size_t hint) const {
    return inside_root(p) ? static_cast<std::int64_t>(find_near(p, hint)) : -1;
  }
};

// A single root leaf.
template <int D>
LinearTree<D> make_root(int root_level);

// Replaces every leaf i with split[i] != 0 (and level > 0) by its 2^D children.
template <int D>
LinearTree<D> split_leaves(const LinearTree<D>& tree, const std::vector<char>& split);

// For each leaf of `before`, its index in `after` when the same cube (anchor
// and level) is a leaf there too, else -1 (one merge of the two key orders).
template <int D>
std::vector<std::int64_t> kept_leaves(const LinearTree<D>& before, const LinearTree<D>& after);

// Splits leaves until any two leaves whose closed cubes touch (across a face,
// an edge or a corner) differ by at most one level. Returns the number of
// splits made.
template <int D>
std::size_t balance(LinearTree<D>& tree);

// The same for a tree that was balanced before some leaves were split:
// `fresh[i]` marks the leaves created since (only their neighbours can violate
// the balance). `fresh` is updated to the new tree.
template <int D>
std::size_t balance_after_split(LinearTree<D>& tree, std::vector<char>& fresh);

// Calls f(k) for every leaf k whose closed cube touches leaf i (i included),
// in a 2:1 balanced tree (a neighbour is at least half as big).
template <class F>
void for_each_touching(const LinearTree<3>& t, std::size_t i, F&& f) {
  f(i);
  const auto a = t.anchor(i);
  const std::int32_t s = t.leaf_size(i);
  for (int c = 0; c < 27; ++c) {
    const int d[3] = {c % 3 - 1, (c / 3) % 3 - 1, c / 9 - 1};
    if (!d[0] && !d[1] && !d[2]) continue;
    // Probe every half of the adjacent region along the axes where it spans the
    // leaf (smaller neighbours are half as big).
    const int n0 = d[0] ? 1 : 2, n1 = d[1] ? 1 : 2, n2 = d[2] ? 1 : 2;
    for (int z = 0; z < n2; ++z)
      for (int y = 0; y < n1; ++y)
        for (int x = 0; x < n0; ++x) {
          const int h[3] = {x, y, z};
          Point<3> p{};
          for (int k = 0; k < 3; ++k)
            p[k] = d[k] < 0 ? a[k] - 1 : (d[k] > 0 ? a[k] + s : a[k] + h[k] * std::max(1, s / 2));
          const std::int64_t n = t.find_near_or_none(p, i);
          if (n >= 0) f(static_cast<std::size_t>(n));
        }
  }
}

// True when the tree is 2:1 balanced (for tests).
template <int D>
bool is_balanced(const LinearTree<D>& tree);

}  // namespace hord::octree
