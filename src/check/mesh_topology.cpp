// Invariants of a labelled simplicial mesh as a union of closed cells.
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <map>

#include "check/boundary_elements.hpp"
#include "complex_invariants.hpp"
#include "hord/mesh_adjacency.hpp"
#include "hord/topology.hpp"
#include "util/flat_key_index.hpp"

namespace hord {

namespace {
template <int D>
bool degenerate(const std::array<std::int32_t, D + 1>& c) {
  for (int i = 0; i <= D; ++i)
    for (int j = i + 1; j <= D; ++j)
      if (c[i] == c[j]) return true;
  return false;
}
// `release`, if set, is `incidence`, freed once it is no longer read.
template <int D>
TopologyInvariants topology_of(const Mesh<D>& mesh, std::int32_t background, const VertexCells* incidence, VertexCells* release,
                               const std::vector<std::int32_t>* neighbors) {
  using detail::GroupedCell;
  TopologyInvariants out;
  out.background = background;
  const std::size_t ncells = mesh.cells.size(), npts = mesh.points.size();
  // Cells with a repeated vertex are not simplices; validity reports them and
  // topology leaves them out.
  std::vector<char> use(ncells);
  for (std::size_t c = 0; c < ncells; ++c) use[c] = mesh.labels[c] != background && !degenerate<D>(mesh.cells[c]);

  VertexCells own_vc;
  if (!incidence) own_vc = vertex_cells<D>(npts, mesh.cells);
  const VertexCells& vc = incidence ? *incidence : own_vc;

  // Region components: same-label cells sharing a vertex are connected.
  detail::UnionFind uf(ncells);
  for (std::size_t v = 0; v < npts; ++v) {
    for (std::int64_t i = vc.offsets[v]; i < vc.offsets[v + 1]; ++i) {
      const std::int32_t c = vc.cells[static_cast<std::size_t>(i)];
      if (!use[static_cast<std::size_t>(c)]) continue;
      for (std::int64_t j = vc.offsets[v]; j < i; ++j) {
        const std::int32_t o = vc.cells[static_cast<std::size_t>(j)];
        if (use[static_cast<std::size_t>(o)] && mesh.labels[static_cast<std::size_t>(o)] == mesh.labels[static_cast<std::size_t>(c)]) {
          uf.unite(c, o);
          break;  // o is already united with every earlier same-label cell
        }
      }
    }
  }
  std::vector<std::int32_t> comp(ncells, -1);
  std::vector<std::int32_t> comp_label;
  std::map<std::int32_t, std::int64_t> label_cells;
  for (std::size_t c = 0; c < ncells; ++c) {
    if (mesh.labels[c] == background) continue;
    ++label_cells[mesh.labels[c]];
    if (!use[c]) continue;
    const auto r = static_cast<std::size_t>(uf.find(static_cast<std::int32_t>(c)));
    if (comp[r] < 0) {
      comp[r] = static_cast<std::int32_t>(comp_label.size());
      comp_label.push_back(mesh.labels[c]);
    }
    comp[c] = comp[r];
  }
  uf.parent = {};
  const std::size_t ncomp = comp_label.size();

  // χ per component, counted at each vertex v over the simplices whose lowest
  // vertex is v: v itself, edges (v,w), faces (v,w1,w2), cells.
  tbb::combinable<std::vector<std::int64_t>> chi_local([&] { return std::vector<std::int64_t>(ncomp, 0); });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, npts, 1024), [&](const auto& r) {
    auto& chi = chi_local.local();
    std::vector<std::pair<std::int32_t, std::int32_t>> inc;   // (component, cell)
    std::vector<std::int32_t> w;
    std::vector<std::pair<std::int32_t, std::int32_t>> f;
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      inc.clear();
      for (std::int64_t i = vc.offsets[v]; i < vc.offsets[v + 1]; ++i) {
        const std::int32_t c = vc.cells[static_cast<std::size_t>(i)];
        if (use[static_cast<std::size_t>(c)]) inc.emplace_back(comp[static_cast<std::size_t>(c)], c);
      }
      std::sort(inc.begin(), inc.end());
      const auto vi = static_cast<std::int32_t>(v);
      for (std::size_t b = 0; b < inc.size();) {
        std::size_t e = b;
        while (e < inc.size() && inc[e].first == inc[b].first) ++e;
        std::int64_t x = 1;  // the vertex
        w.clear();
        f.clear();
        for (std::size_t k = b; k < e; ++k) {
          const auto& cell = mesh.cells[static_cast<std::size_t>(inc[k].second)];
          bool lowest = true;
          for (auto u : cell) {
            if (u > vi) w.push_back(u);
            if (u < vi) lowest = false;
          }
          if (lowest) x += (D & 1) ? -1 : 1;  // the cell itself
          if constexpr (D == 3) {
            for (int i = 0; i < 4; ++i)
              for (int j = i + 1; j < 4; ++j)
                if (cell[i] > vi && cell[j] > vi) f.emplace_back(std::min(cell[i], cell[j]), std::max(cell[i], cell[j]));
          }
        }
        std::sort(w.begin(), w.end());
        x -= std::unique(w.begin(), w.end()) - w.begin();
        if constexpr (D == 3) {
          std::sort(f.begin(), f.end());
          x += std::unique(f.begin(), f.end()) - f.begin();
        }
        chi[static_cast<std::size_t>(inc[b].first)] += x;
        b = e;
      }
    }
  });
  std::vector<std::int64_t> chi(ncomp, 0);
  chi_local.combine_each([&](const std::vector<std::int64_t>& c) {
    for (std::size_t i = 0; i < ncomp; ++i) chi[i] += c[i];
  });

  std::map<std::int32_t, std::size_t> mat_index;
  for (const auto& [l, count] : label_cells) {
    mat_index[l] = out.materials.size();
    MaterialTopology m;
    m.label = l;
    m.cells = count;
    out.materials.push_back(m);
  }
  for (std::size_t c = 0; c < ncomp; ++c) out.materials[mat_index[comp_label[c]]].region.euler.push_back(chi[c]);
  for (auto& m : out.materials) std::sort(m.region.euler.begin(), m.region.euler.end());

  // Interfaces and boundaries from facet adjacency.
  std::vector<std::int32_t> own_nb;
  if (!neighbors) own_nb = facet_neighbors<D>(npts, mesh.cells, &vc);
  const std::vector<std::int32_t>& nb = neighbors ? *neighbors : own_nb;
  // The incidence and the components are not read beyond this point: not
  // held beside the boundary complex.
  own_vc = {};
  if (release) *release = {};
  comp = {};
  // Groups: one boundary per material (by label, flat), then one per label
  // pair in order of first appearance (flat index on the packed pair).
  std::map<std::int32_t, std::int32_t> bnd_group;
  std::int32_t ng = 0;
  for (const auto& m : out.materials) bnd_group[m.label] = ng++;
  // Mesh labels are any int32 (a mesh read from a file): flat only over a
  // label range of at most 2^16.
  std::vector<std::int32_t> bnd_of;  // label - lowest label -> group
  const std::int64_t lowest = out.materials.empty() ? 0 : out.materials.front().label;
  const bool flat = !out.materials.empty() && std::int64_t(out.materials.back().label) - lowest < (std::int64_t(1) << 16);
  if (flat) {
    bnd_of.assign(static_cast<std::size_t>(out.materials.back().label - lowest + 1), -1);
    for (const auto& [l, g] : bnd_group) bnd_of[static_cast<std::size_t>(l - lowest)] = g;
  }
  auto boundary_group = [&](std::int32_t l) { return flat ? bnd_of[static_cast<std::size_t>(l - lowest)] : bnd_group[l]; };
  util::FlatKeyIndex pair_index;
  std::vector<std::pair<std::int32_t, std::int32_t>> group_pair;  // per pair group (from ng0)
  const std::int32_t ng0 = ng;
  auto group_of_pair = [&](std::int32_t a, std::int32_t b) {
    const auto lo = static_cast<std::uint32_t>(std::min(a, b)), hi = static_cast<std::uint32_t>(std::max(a, b));
    bool fresh = false;
    const std::int32_t g = pair_index.find_or_add(std::uint64_t(lo) << 32 | hi, ng, fresh);
    if (fresh) ++ng, group_pair.emplace_back(std::min(a, b), std::max(a, b));
    return g;
  };
  auto facets = detail::mesh_boundary_facets(mesh, nb, use, background);
  std::vector<GroupedCell<D, std::int32_t>> cells;
  cells.reserve(facets.size() * 2);
  for (const auto& f : facets) {
    GroupedCell<D, std::int32_t> gc{boundary_group(f.inside), {}};
    for (int k = 0; k < D; ++k) gc.v[k] = f.v[k];
    cells.push_back(gc);
    // Each interface facet once: from its lower-label side, or from the material against background.
    if (f.outside == background || f.inside < f.outside) {
      gc.group = group_of_pair(f.inside, f.outside);
      cells.push_back(gc);
    }
  }
  facets = {};  // not held beside the grouped cells (this is refinement's peak)
  std::map<std::pair<std::int32_t, std::int32_t>, std::int32_t> pair_group;  // sorted, for the output
  for (std::size_t k = 0; k < group_pair.size(); ++k) pair_group[group_pair[k]] = ng0 + static_cast<std::int32_t>(k);
  std::vector<std::int64_t> group_facets(static_cast<std::size_t>(ng), 0);
  for (const auto& c : cells) ++group_facets[static_cast<std::size_t>(c.group)];
  auto inv = detail::complex_invariants<D, std::int32_t>(std::move(cells), ng);
  out.interfaces = detail::interface_topologies(pair_group, group_facets, inv);
  for (auto& m : out.materials) m.boundary = inv[static_cast<std::size_t>(bnd_group[m.label])];
  return out;
}
}  // namespace

template <int D>
TopologyInvariants mesh_topology(const Mesh<D>& mesh, std::int32_t background, const VertexCells* incidence,
                                 const std::vector<std::int32_t>* neighbors) {
  return topology_of(mesh, background, incidence, nullptr, neighbors);
}

template <int D>
TopologyInvariants mesh_topology(const Mesh<D>& mesh, std::int32_t background, VertexCells&& incidence,
                                 const std::vector<std::int32_t>& neighbors) {
  return topology_of(mesh, background, &incidence, &incidence, &neighbors);
}

template TopologyInvariants mesh_topology(const Mesh<2>&, std::int32_t, const VertexCells*, const std::vector<std::int32_t>*);
template TopologyInvariants mesh_topology(const Mesh<3>&, std::int32_t, const VertexCells*, const std::vector<std::int32_t>*);
template TopologyInvariants mesh_topology(const Mesh<2>&, std::int32_t, VertexCells&&, const std::vector<std::int32_t>&);
template TopologyInvariants mesh_topology(const Mesh<3>&, std::int32_t, VertexCells&&, const std::vector<std::int32_t>&);

}  // namespace hord
