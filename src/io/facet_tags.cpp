// Facet tags: the boundary facets of a volume mesh, tagged by the unordered
// pair of materials on their two sides (numbering and orientation in
// mesh_io.hpp). Derived from the cells and labels alone, like
// extract_interfaces, but hull facets of background cells are kept too.
#include <algorithm>
#include <fmt/format.h>

#include "hord/error.hpp"
#include "hord/mesh_adjacency.hpp"
#include "hord/mesh_io.hpp"

namespace hord {

template <int D>
FacetTags<D> facet_tags(const Mesh<D>& mesh, std::int32_t background) {
  FacetTags<D> out;
  out.background = background;
  const std::vector<std::int32_t> nb = facet_neighbors<D>(mesh.points.size(), mesh.cells);
  struct Raw {
    std::array<std::int32_t, D> facet;
    std::array<std::int32_t, 2> sides;
  };
  std::vector<Raw> raw;
  for (std::size_t c = 0; c < mesh.cells.size(); ++c) {
    const std::int32_t lc = mesh.labels[c];
    for (int f = 0; f <= D; ++f) {
      const std::int32_t n = nb[c * (D + 1) + static_cast<std::size_t>(f)];
      if (n == kNonManifold)
        throw Failure(fmt::format("facet {} of cell {} is shared by three or more cells (non-manifold mesh)", f, c));
      std::int32_t ln = background;
      if (n >= 0) {
        ln = mesh.labels[static_cast<std::size_t>(n)];
        if (ln == lc) continue;  // inside one material
        // A facet between two cells is taken once: from the side that is not
        // the background, and between two materials from the lower label.
        const bool from_here = lc == background ? false : (ln == background ? true : lc < ln);
        if (!from_here) continue;
      }  // else a hull facet, against the outside (= background)
      // Here the facet leaves cell c: oriented outward from c (kOutwardFacets).
      Raw r;
      const auto& local = kOutwardFacets<D>[static_cast<std::size_t>(f)];
      for (std::size_t k = 0; k < D; ++k) r.facet[k] = mesh.cells[c][static_cast<std::size_t>(local[k])];
      r.sides = {lc, ln};
      raw.push_back(r);
    }
  }
  auto key = [](const std::array<std::int32_t, 2>& s) {
    return std::array<std::int32_t, 2>{std::min(s[0], s[1]), std::max(s[0], s[1])};
  };
  for (const Raw& r : raw) out.pairs.push_back(key(r.sides));
  std::sort(out.pairs.begin(), out.pairs.end());
  out.pairs.erase(std::unique(out.pairs.begin(), out.pairs.end()), out.pairs.end());
  // Counting sort by tag keeps the cell order within a tag.
  std::vector<std::int32_t> tag_of(raw.size());
  out.begin.assign(out.pairs.size() + 1, 0);
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const auto it = std::lower_bound(out.pairs.begin(), out.pairs.end(), key(raw[i].sides));
    tag_of[i] = static_cast<std::int32_t>(it - out.pairs.begin()) + 1;
    ++out.begin[static_cast<std::size_t>(tag_of[i])];
  }
  for (std::size_t t = 0; t < out.pairs.size(); ++t) out.begin[t + 1] += out.begin[t];
  std::vector<std::size_t> next(out.begin.begin(), out.begin.end() - 1);
  out.facets.resize(raw.size());
  out.tags.resize(raw.size());
  out.sides.resize(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const std::size_t at = next[static_cast<std::size_t>(tag_of[i] - 1)]++;
    out.facets[at] = raw[i].facet;
    out.tags[at] = tag_of[i];
    out.sides[at] = raw[i].sides;
  }
  return out;
}

std::string facet_tag_name(const std::array<std::int32_t, 2>& pair, std::int32_t background) {
  if (pair[0] == background) return fmt::format("boundary_{}", pair[1]);
  if (pair[1] == background) return fmt::format("boundary_{}", pair[0]);
  return fmt::format("interface_{}_{}", pair[0], pair[1]);
}

namespace {
std::string with_suffix(const std::string& path, const std::string& suffix) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + suffix;
  return path.substr(0, dot) + suffix;
}
}  // namespace

std::string facets_vtu_path(const std::string& vtu_path) { return with_suffix(vtu_path, "_facets.vtu"); }
std::string xdmf_h5_path(const std::string& xdmf_path) { return with_suffix(xdmf_path, ".h5"); }

template FacetTags<2> facet_tags(const Mesh<2>&, std::int32_t);
template FacetTags<3> facet_tags(const Mesh<3>&, std::int32_t);

}  // namespace hord
