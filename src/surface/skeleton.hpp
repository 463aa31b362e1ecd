// The skeleton of a balanced octree: minimal faces (the face of the smaller of
// two face-adjacent leaves, or of a leaf against the outside) and minimal edges
// (leaf edges not subdivided by a smaller leaf), with the leaves around them.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "octree/linear_tree.hpp"

namespace hord::surface {

using octree::LinearTree;
using octree::Point;

template <int D>
struct MinFace {
  std::int32_t axis;     // normal axis
  Point<D> anchor;       // lowest corner (voxel-corner coordinates, root-local)
  std::int32_t size;     // side length in voxels
  std::int32_t below;    // leaf on the negative side, -1 outside the root
  std::int32_t above;    // leaf on the positive side, -1 outside the root
};

// An edge along `axis` from `anchor` of `length` voxels; `around` are the up to
// four leaves containing it (-1: outside the root), in the cyclic order of the
// quadrants (-,-) (+,-) (+,+) (-,+) of the two other axes (axis+1, axis+2).
struct MinEdge {
  std::int32_t axis;
  Point<3> anchor;
  std::int32_t length;
  std::array<std::int32_t, 4> around;  // leaf indices (32 bits: a tree has fewer than 2^31 leaves)
  bool full_in_all = true;  // a full edge of every leaf around it
};

// Both sorted by (axis, anchor), which is unique among minimal faces (edges).
template <int D>
std::vector<MinFace<D>> minimal_faces(const LinearTree<D>& tree);

std::vector<MinEdge> minimal_edges(const LinearTree<3>& tree);

// The minimal faces (edges) leaf i owns, appended to out: each one has exactly
// one owner among the leaves beside (around) it, so over all leaves these are
// the lists above, unsorted.
template <int D>
void owned_min_faces(const LinearTree<D>& tree, std::size_t i, std::vector<MinFace<D>>& out);
void owned_min_edges(const LinearTree<3>& tree, std::size_t i, std::vector<MinEdge>& out);

}  // namespace hord::surface
