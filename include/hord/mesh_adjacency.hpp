// Cell-to-cell adjacency across facets, for any simplicial mesh.
//
// Facet f of a cell is the cell minus its vertex f. For a positively oriented
// cell these vertex orders are outward: tetrahedron (1,2,3) (0,3,2) (0,1,3)
// (0,2,1); triangle (1,2) (2,0) (0,1).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

namespace hord {

template <int D>
inline constexpr std::array<std::array<int, D>, D + 1> kOutwardFacets{};
template <>
inline constexpr std::array<std::array<int, 3>, 4> kOutwardFacets<3>{{{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}}};
template <>
inline constexpr std::array<std::array<int, 2>, 3> kOutwardFacets<2>{{{1, 2}, {2, 0}, {0, 1}}};

inline constexpr std::int32_t kNoNeighbor = -1;    // facet on the mesh boundary
inline constexpr std::int32_t kNonManifold = -2;   // facet shared by three or more cells

// Vertex -> incident cells, compressed rows: cells of vertex v are
// cells[offsets[v] .. offsets[v+1]).
struct VertexCells {
  std::vector<std::int64_t> offsets;
  std::vector<std::int32_t> cells;
};

template <int D>
VertexCells vertex_cells(std::size_t num_points, const std::vector<std::array<std::int32_t, D + 1>>& cells);

// neighbors[c * (D+1) + f] = the cell sharing facet f of cell c, kNoNeighbor or
// kNonManifold. Cells with repeated vertices have no neighbours. Parallel.
template <int D>
std::vector<std::int32_t> facet_neighbors(std::size_t num_points,
                                          const std::vector<std::array<std::int32_t, D + 1>>& cells,
                                          const VertexCells* incidence = nullptr);

}  // namespace hord
