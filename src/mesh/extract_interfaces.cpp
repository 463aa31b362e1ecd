#include "hord/mesh.hpp"
#include "hord/mesh_adjacency.hpp"

namespace hord {

template <int D>
InterfaceMesh<D> extract_interfaces(const Mesh<D>& mesh, std::int32_t outside_label) {
  InterfaceMesh<D> out;
  out.points = mesh.points;
  const auto nb = facet_neighbors<D>(mesh.points.size(), mesh.cells);
  for (std::size_t c = 0; c < mesh.cells.size(); ++c) {
    const std::int32_t lc = mesh.labels[c];
    if (lc == outside_label) continue;  // taken from the material side
    for (int f = 0; f <= D; ++f) {
      const std::int32_t n = nb[c * (D + 1) + f];
      std::int32_t ln = outside_label;
      if (n >= 0) ln = mesh.labels[static_cast<std::size_t>(n)];
      if (ln == lc) continue;
      // Each facet between two materials is taken once, from its lower-label cell.
      if (ln != outside_label && ln < lc) continue;
      std::array<std::int32_t, D> facet{};
      for (int k = 0; k < D; ++k) facet[k] = mesh.cells[c][kOutwardFacets<D>[f][k]];
      const bool lower_first = (ln == outside_label) ? (lc < ln) : true;
      if (!lower_first) std::swap(facet[0], facet[1]);  // orient out of the outside cell
      out.facets.push_back(facet);
      out.sides.push_back(lower_first ? std::array<std::int32_t, 2>{lc, ln} : std::array<std::int32_t, 2>{ln, lc});
    }
  }
  return out;
}

template InterfaceMesh<2> extract_interfaces(const Mesh<2>&, std::int32_t);
template InterfaceMesh<3> extract_interfaces(const Mesh<3>&, std::int32_t);

}  // namespace hord
