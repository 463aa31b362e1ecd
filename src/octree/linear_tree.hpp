// A linear octree (D = 3) or quadtree (D = 2): the leaves as a sorted array of
// Morton keys and levels, no pointers. A leaf of level l is a cube of 2^l
// voxels per side whose anchor (lowest corner, in voxels relative to the root's
// corner) is a multiple of 2^l. This maps directly onto a distributed forest
// (p4est): a contiguous key range per process.
#pragma once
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

// True when the tree is 2:1 balanced (for tests).
template <int D>
bool is_balanced(const LinearTree<D>& tree);

}  // namespace hord::octree
