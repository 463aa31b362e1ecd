// The two boundaries that fidelity and topology compare:
// - image faces: voxel faces (pixel edges in 2D) between different labels, on
//   the measurement grid, outside the grid counting as background;
// - mesh facets: facets of cells whose neighbour across carries another label
//   (no neighbour, several neighbours, or a background cell count as background).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "hord/iso_grid.hpp"
#include "hord/mesh.hpp"
#include "hord/topology.hpp"

namespace hord::detail {

// Face normal to `axis` at lattice point p, separating grid cell p - e_axis
// (label `below`) from cell p (label `above`).
template <int D>
struct ImageFace {
  Label below, above;
  std::int32_t axis;
  IVec<D> p;
};

template <int D>
std::vector<ImageFace<D>> image_faces(const IsoGrid<D>& grid, const std::vector<Label>& labels, Label background);

// image_topology (hord/topology.hpp) given the grid's image faces, as
// image_faces makes them (e.g. a fidelity reference's on the same grid), or
// null to make them.
template <int D>
TopologyInvariants image_topology(const IsoGrid<D>& grid, Label background, const std::vector<ImageFace<D>>* faces);

// Facet of a cell labelled `inside` whose other side is `outside`; vertices in
// the cell's outward order.
template <int D>
struct MeshFacet {
  std::int32_t inside, outside;
  std::array<std::int32_t, D> v;
};

// `use[c]` false excludes cell c (treated as background). `neighbors` is the
// output of facet_neighbors.
template <int D>
std::vector<MeshFacet<D>> mesh_boundary_facets(const Mesh<D>& mesh, const std::vector<std::int32_t>& neighbors,
                                               const std::vector<char>& use, std::int32_t background);

// The voxel row (axis 0) through coordinates q[1..D-1] of a grid of `dims`,
// numbered as the labels are stored (row r holds cells r * dims[0] + [0,
// dims[0])), or -1 outside the grid; q[0] is ignored.
template <int D>
std::int64_t voxel_row(const IVec<D>& q, const IVec<D>& dims) {
  std::int64_t row = 0;
  for (int a = D - 1; a >= 1; --a) {
    if (q[a] < 0 || q[a] >= dims[a]) return -1;
    row = row * dims[a] + q[a];
  }
  return row;
}

// Labels of every grid cell, materialised (the grid may be a resampling map).
template <int D>
std::vector<Label> grid_labels(const IsoGrid<D>& grid);

// The same, without a copy when the grid is its image's own: the image's
// labels, else grid_labels(grid) kept in `storage`.
template <int D>
const std::vector<Label>& grid_labels(const IsoGrid<D>& grid, std::vector<Label>& storage) {
  if (grid.identity) return grid.image->labels;
  storage = grid_labels(grid);
  return storage;
}

}  // namespace hord::detail
