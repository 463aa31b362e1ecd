// The element-size bound (--max-edge) in the octree: a leaf's fill has no edge
// longer than the leaf's size (cones from the centre, at most sqrt(D)/2 of it,
// over fans of the leaf's minimal faces, whose boundary edges are at most a
// face edge) except the fill's diagonals (sqrt(2) and sqrt(3) times it), which
// it draws only within the bound; so leaves no larger than the bound give a
// fill within it.
#pragma once
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "octree/label_summary.hpp"
#include "octree/linear_tree.hpp"

namespace hord::surface {

// The level of the largest leaf whose edge (2^level voxels) is at most `edge`
// voxels; -1 when edge < 1 (not even a one-voxel leaf fits).
inline int max_leaf_level(double edge) {
  if (!(edge >= 1.0)) return -1;
  int l = 0;
  while (l < 30 && std::ldexp(1.0, l + 1) <= edge) ++l;
  return l;
}

// Does the size bound make leaf i split? Leaves the fill skips (only the
// background, unless it is output) carry no elements and keep their size.
inline bool too_large(std::uint8_t level, const octree::LabelSet& labels, int max_level, Label background,
                      bool bound_background) {
  if (max_level < 0 || level <= max_level) return false;
  return bound_background || !(labels.n == 1 && labels.a == background);
}

// Splits (with 2:1 balance) until no leaf that gets filled is above max_level.
// Returns {size splits, balance splits}.
template <int D>
std::pair<std::int64_t, std::int64_t> presplit_size(octree::LinearTree<D>& tree, const octree::LabelPyramid<D>& pyramid,
                                                    int max_level, Label background, bool bound_background) {
  std::int64_t sized = 0, balance = 0;
  if (max_level < 0) return {0, 0};
  while (true) {
    std::vector<char> split(tree.size(), 0);
    std::int64_t n = 0;
    for (std::size_t i = 0; i < tree.size(); ++i)
      if (too_large(tree.levels[i], pyramid.query(tree.anchor(i), tree.levels[i]), max_level, background, bound_background))
        split[i] = 1, ++n;
    if (!n) break;
    sized += n;
    tree = octree::split_leaves(tree, split);
    balance += static_cast<std::int64_t>(octree::balance(tree));
  }
  return {sized, balance};
}

}  // namespace hord::surface
