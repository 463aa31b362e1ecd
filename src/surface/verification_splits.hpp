// Shared by the octree and quadtree loops: where the filled mesh's topology
// differs from the image's, which leaves to refine.
#pragma once
#include <set>
#include <vector>

#include "octree/label_summary.hpp"
#include "octree/linear_tree.hpp"
#include "octree/rooted_grid.hpp"

namespace hord::surface {

// Calls mark(leaf or -1) for every leaf whose closed cell holds half-voxel
// lattice point p (the voxels touching it).
template <int D, class Mark>
void mark_leaves_at(const octree::LinearTree<D>& tree, const octree::Lattice<D>& p, Mark&& mark) {
  for (int c = 0; c < (1 << D); ++c) {
    octree::Point<D> q{};
    bool ok = true;
    for (int a = 0; a < D; ++a) {
      const int lo = p[a] % 2 == 0 ? p[a] / 2 - 1 : (p[a] - 1) / 2;
      const int span = p[a] % 2 == 0 ? 2 : 1;
      const int bit = (c >> a) & 1;
      if (bit >= span) ok = false;
      q[a] = lo + bit;
    }
    if (ok) mark(tree.find_or_none(q));
  }
}

// When no singular point explains a mismatch: every two-material leaf holding
// a bad label, and the owners of every surface facet touching one.
template <class Mark>
void mark_leaves_of_labels(const std::vector<octree::LabelSet>& leaf_labels, const std::vector<std::array<Label, 2>>& sides,
                           const std::vector<std::array<std::int64_t, 2>>& owners, const std::set<std::int32_t>& bad,
                           Mark&& mark) {
  for (std::size_t i = 0; i < leaf_labels.size(); ++i) {
    const auto& ls = leaf_labels[i];
    if (ls.n == 2 && (bad.count(ls.a) || bad.count(ls.b))) mark(static_cast<std::int64_t>(i));
  }
  for (std::size_t t = 0; t < sides.size(); ++t)
    if (bad.count(sides[t][0]) || bad.count(sides[t][1]))
      for (auto leaf : owners[t]) mark(leaf);
}

// Marks for splitting (in `split`, leaves of level > 0 only) the leaves
// around every point where the boundary complexes differ; if there are none,
// every leaf carrying a bad label's surface. Returns how many leaves.
template <int D>
std::size_t split_around(const octree::LinearTree<D>& tree, const std::vector<octree::Lattice<D>>& points,
                         const std::vector<octree::LabelSet>& leaf_labels, const std::vector<std::array<Label, 2>>& sides,
                         const std::vector<std::array<std::int64_t, 2>>& owners, const std::set<std::int32_t>& bad,
                         std::vector<char>& split) {
  std::size_t n = 0;
  auto mark = [&](std::int64_t leaf) {
    if (leaf >= 0 && tree.levels[static_cast<std::size_t>(leaf)] > 0 && !split[static_cast<std::size_t>(leaf)]) {
      split[static_cast<std::size_t>(leaf)] = 1;
      ++n;
    }
  };
  for (const auto& p : points) mark_leaves_at<D>(tree, p, mark);
  // No singular point explains it: refine every leaf carrying a bad material's surface.
  if (n == 0) mark_leaves_of_labels(leaf_labels, sides, owners, bad, mark);
  return n;
}

// Pre-split (with 2:1 balance) until no leaf holds three or more labels.
// Returns {material splits, balance splits}.
template <int D>
std::pair<std::int64_t, std::int64_t> presplit_materials(octree::LinearTree<D>& tree, const octree::LabelPyramid<D>& pyramid) {
  std::int64_t materials = 0, balance = 0;
  std::vector<char> fresh(tree.size(), 1);  // the leaves that may violate the balance
  while (true) {
    balance += static_cast<std::int64_t>(octree::balance_after_split(tree, fresh));
    std::vector<char> split(tree.size(), 0);
    std::int64_t n = 0;
    for (std::size_t i = 0; i < tree.size(); ++i)
      if (tree.levels[i] > 0 && pyramid.query(tree.anchor(i), tree.levels[i]).n >= 3) split[i] = 1, ++n;
    if (!n) break;
    materials += n;
    // The tree is balanced: only the new children can violate it.
    fresh.clear();
    for (std::size_t i = 0; i < tree.size(); ++i)
      fresh.insert(fresh.end(), split[i] ? std::size_t(1) << D : 1, split[i]);
    tree = octree::split_leaves(tree, split);
  }
  return {materials, balance};
}

}  // namespace hord::surface
