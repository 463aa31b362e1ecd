// The report's summary of a refined tree (octree or quadtree): leaves per
// level, two-material leaves, splits by cause.
#pragma once
#include "hord/surface.hpp"

namespace hord::surface {

// R: Refined (3D) or Refined2 (2D).
template <class R>
OctreeSummary summarise_tree(const R& rf) {
  OctreeSummary s;
  s.rounds = rf.stats.rounds;
  s.leaves = static_cast<std::int64_t>(rf.tree.size());
  s.leaves_per_level.assign(static_cast<std::size_t>(rf.tree.root_level) + 1, 0);
  for (auto l : rf.tree.levels) ++s.leaves_per_level[l];
  for (const auto& ls : rf.analysis.leaf_labels) s.two_material_leaves += ls.n == 2;
  const auto& r = rf.stats.reasons;
  s.split_materials = rf.stats.material_splits + r.materials;
  s.split_manifold = r.manifold;
  s.split_interface = r.interface_disk;
  s.split_edges = r.edges;
  s.split_faces = r.faces;
  s.split_cycle = r.cycle;
  s.split_fidelity = rf.stats.fidelity_splits;
  s.split_balance = rf.stats.balance_splits;
  s.split_verification = rf.stats.verification_splits;
  s.split_size = rf.stats.size_splits;
  s.root_level = rf.tree.root_level;
  for (std::size_t a = 0; a < rf.rooted.origin.size(); ++a) s.root_origin[a] = rf.rooted.origin[a];
  return s;
}

}  // namespace hord::surface
