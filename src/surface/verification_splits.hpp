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

}  // namespace hord::surface
