// Simplicial meshes in world coordinates: tetrahedral (D = 3) and triangle
// (D = 2) meshes with one material label per cell, and interface meshes (the
// triangles or segments separating two materials).
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "hord/image.hpp"

namespace hord {

template <int D>
struct Mesh {
  static constexpr int dimension = D;
  std::vector<Vec<D>> points;                        // world coordinates
  std::vector<std::array<std::int32_t, D + 1>> cells;  // 0-based point indices
  std::vector<std::int32_t> labels;                  // material per cell
  std::optional<Frame<D>> frame;                     // image frame it was made from, if known
};

using TetMesh = Mesh<3>;
using TriMesh = Mesh<2>;

// Facets (triangles in 3D, segments in 2D) separating two labels. The facet is
// oriented so that its normal (right-hand rule in 3D; in 2D the segment a->b has
// its normal to the right, (dy, -dx)) points from sides[i][0] into sides[i][1].
// Outside the mesh is reported as `outside_label` (the background).
template <int D>
struct InterfaceMesh {
  std::vector<Vec<D>> points;
  std::vector<std::array<std::int32_t, D>> facets;
  std::vector<std::array<std::int32_t, 2>> sides;
};

// All facets of `mesh` whose two sides carry different labels, each once. The
// unmeshed outside and cells labelled `outside_label` both count as
// `outside_label`. sides[i][0] < sides[i][1], and facet i is oriented from
// sides[i][0] into sides[i][1]. Points are those of `mesh` (same indices).
template <int D>
InterfaceMesh<D> extract_interfaces(const Mesh<D>& mesh, std::int32_t outside_label = 0);

}  // namespace hord
