// Validity of a simplicial mesh in u-space: orientation, duplicates, facet
// sharing, folds, cracks (boundary facets whose outside is meshed) and
// intersections between boundary facets.
#pragma once
#include <vector>

#include "hord/check.hpp"
#include "hord/mesh_adjacency.hpp"

namespace hord::detail {

// Integer coordinates for predicates: u * kPredicateScale rounded. Exact when
// the mesh is on the 1/1024 lattice; within 1e-6 voxel otherwise.
inline constexpr double kPredicateScale = 1 << 20;

template <int D>
struct MeshGeometry {
  const Mesh<D>* mesh = nullptr;
  std::vector<Vec<D>> u;                          // u-space points
  std::vector<std::array<std::int64_t, D>> iu;   // u * kPredicateScale, rounded
  bool lattice = false;
  int handedness = 1;                             // sign of det(direction): world orientation = handedness * u orientation
  VertexCells incidence;
  std::vector<std::int32_t> neighbors;            // facet_neighbors
};

template <int D>
ValidityReport mesh_validity(const MeshGeometry<D>& g, std::int32_t background, double unit_volume);

}  // namespace hord::detail
