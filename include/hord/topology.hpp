// Topological invariants of a labelled image and of a labelled mesh, computed
// the same combinatorial way on both so that they can be compared:
//
// - per material L, the region R_L (union of closed voxel cubes, or of closed
//   cells of the mesh): number of connected components and the Euler
//   characteristic of each component (χ = V − E + F − C over the cells of the
//   closure);
// - per material L, the boundary complex ∂L (closed voxel faces, or mesh facets,
//   separating L from anything else): its components and their χ;
// - per pair of touching materials A < B (background included, as the label
//   `background`): the interface complex (facets separating A from B): its
//   components and their χ.
//
// Outside the image (or the mesh) counts as background. These invariants are
// equal for homeomorphic stratified pairs; a mismatch proves the mesh is not.
#pragma once
#include <cstdint>
#include <string>
#include <set>
#include <vector>

#include "hord/image.hpp"
#include "hord/iso_grid.hpp"
#include "hord/mesh.hpp"
#include "hord/mesh_adjacency.hpp"

namespace hord {

// Components of a closed complex with the Euler characteristic of each, sorted.
struct ComplexInvariants {
  std::vector<std::int64_t> euler;  // one per component, ascending
  std::int64_t components() const { return static_cast<std::int64_t>(euler.size()); }
  std::int64_t total_euler() const;
  bool operator==(const ComplexInvariants&) const = default;
};

struct MaterialTopology {
  std::int32_t label = 0;
  std::int64_t cells = 0;     // voxels, or mesh cells
  ComplexInvariants region;   // components of R_L and their χ
  ComplexInvariants boundary; // ∂L
};

struct InterfaceTopology {
  std::int32_t a = 0, b = 0;  // a < b; either may be the background
  std::int64_t facets = 0;    // voxel faces, or mesh facets
  ComplexInvariants complex;
};

struct TopologyInvariants {
  std::int32_t background = 0;
  std::vector<MaterialTopology> materials;    // sorted by label, background excluded
  std::vector<InterfaceTopology> interfaces;  // sorted by (a, b)
};

// Invariants of the image as seen on `grid` (the isotropic lattice, or the
// native voxels when grid is the identity over the image).
template <int D>
TopologyInvariants image_topology(const IsoGrid<D>& grid, Label background);

// Invariants of the mesh (geometry is not used: only cells and labels). Cells
// labelled `background` count as background.
// `incidence` and `neighbors` (from mesh_adjacency.hpp) are computed when null.
template <int D>
TopologyInvariants mesh_topology(const Mesh<D>& mesh, std::int32_t background, const VertexCells* incidence = nullptr,
                                 const std::vector<std::int32_t>* neighbors = nullptr);
// The same, taking the incidence over: it is freed as soon as the regions are
// counted, before the boundary complexes are built (the peak of a large mesh).
template <int D>
TopologyInvariants mesh_topology(const Mesh<D>& mesh, std::int32_t background, VertexCells&& incidence,
                                 const std::vector<std::int32_t>& neighbors);

// Human-readable mismatches, empty if all invariants agree.
std::vector<std::string> compare_topology(const TopologyInvariants& image, const TopologyInvariants& mesh);

// The labels involved in any mismatch: materials whose region or boundary
// differs or that are in one only, and both sides of every differing interface.
std::set<std::int32_t> mismatched_labels(const TopologyInvariants& image, const TopologyInvariants& mesh);

}  // namespace hord
