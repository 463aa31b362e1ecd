// Gmsh writer: MSH 4.1 and 2.2, ASCII and binary.
//
// Labels become physical groups (tag mapping in mesh_io.hpp: L >= 1 is tag L,
// labels <= 0 get tags above the largest label; every group is named
// "material_<label>"). MSH 4.1 has one entity of dimension D per label; each
// node is written once, in the block of the first entity (lowest label) whose
// cells use it; elements are written per entity. Node tag = point index + 1,
// element tag = cell index + 1, so the reader (which orders by tag) restores
// the original order. MSH 2.2 keeps the cells in their original order.
//
// Facet tags (optional, mesh_io.hpp): one entity of dimension D-1 per tag
// (physical group of that dimension named boundary_A / interface_A_B), listed
// in the bounding entities of the volume entities; their nodes are written in
// the first facet entity using them; facet elements come after the cells.
#include <algorithm>
#include <limits>

#include "io/mesh_io_impl.hpp"
#include "io/text_scan.hpp"

namespace hord::io {

namespace {

struct Group {
  std::int32_t label;
  std::int32_t tag;    // physical tag = entity tag
  bool physical;       // false only for the placeholder entity of a cell-less mesh
  std::array<double, 6> box{};
};

template <int D>
std::vector<Group> make_groups(const Mesh<D>& mesh, const LabelBlocks& blocks) {
  std::vector<Group> g;
  std::int64_t next_tag = 1;
  if (!blocks.labels.empty()) next_tag = std::max<std::int64_t>(blocks.labels.back(), 0) + 1;
  for (std::size_t k = 0; k < blocks.labels.size(); ++k) {
    const std::int32_t l = blocks.labels[k];
    const std::int64_t tag = l >= 1 ? l : next_tag++;  // labels ascending, so <= 0 come first
    if (tag > std::numeric_limits<std::int32_t>::max())
      throw Failure(fmt::format("label {} cannot be given a Gmsh physical tag (too many labels <= 0)", l));
    Group gr{l, static_cast<std::int32_t>(tag), true, {}};
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    if constexpr (D == 2) lo[2] = hi[2] = 0;
    for (std::size_t i = blocks.begin[k]; i < blocks.begin[k + 1]; ++i)
      for (const std::int32_t v : mesh.cells[static_cast<std::size_t>(blocks.order[i])])
        for (int a = 0; a < D; ++a) {
          const double x = mesh.points[static_cast<std::size_t>(v)][a];
          lo[a] = std::min(lo[a], x);
          hi[a] = std::max(hi[a], x);
        }
    gr.box = {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]};
    g.push_back(gr);
  }
  if (g.empty() && !mesh.points.empty()) {  // nodes need an entity even without cells
    double lo[3] = {HUGE_VAL, HUGE_VAL, 0}, hi[3] = {-HUGE_VAL, -HUGE_VAL, 0};
    if constexpr (D == 3) lo[2] = HUGE_VAL, hi[2] = -HUGE_VAL;
    for (const auto& p : mesh.points)
      for (int a = 0; a < D; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
    g.push_back({0, 1, false, {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]}});
  }
  return g;
}

template <int D>
double coord(const Mesh<D>& mesh, std::size_t p, int a) {
  return a < D ? mesh.points[p][a] : 0.0;
}

// Facet entities: tag t = facet tag t, box of its facets.
template <int D>
std::vector<Group> make_facet_groups(const Mesh<D>& mesh, const FacetTags<D>* ft) {
  std::vector<Group> g;
  if (!ft) return g;
  for (std::size_t t = 0; t < ft->pairs.size(); ++t) {
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    if constexpr (D == 2) lo[2] = hi[2] = 0;
    for (std::size_t i = ft->begin[t]; i < ft->begin[t + 1]; ++i)
      for (const std::int32_t v : ft->facets[i])
        for (int a = 0; a < D; ++a) {
          const double x = mesh.points[static_cast<std::size_t>(v)][a];
          lo[a] = std::min(lo[a], x);
          hi[a] = std::max(hi[a], x);
        }
    g.push_back({0, static_cast<std::int32_t>(t + 1), true, {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]}});
  }
  return g;
}

// Signed facet entities bounding the volume entity of `label`: +t when the
// normals of tag t point out of it (it is sides[0] of those facets).
template <int D>
std::vector<std::int32_t> bounding(const FacetTags<D>* ft, std::int32_t label) {
  std::vector<std::int32_t> b;
  if (!ft) return b;
  for (std::size_t t = 0; t < ft->pairs.size(); ++t) {
    const auto& pr = ft->pairs[t];
    if (pr[0] != label && pr[1] != label) continue;
    const auto& sides = ft->sides[ft->begin[t]];  // every facet of a tag has the same sides
    b.push_back(sides[0] == label ? static_cast<std::int32_t>(t + 1) : -static_cast<std::int32_t>(t + 1));
  }
  return b;
}

template <int D>
void physical_names(BufferedOut& w, const std::vector<Group>& groups, const FacetTags<D>* ft) {
  std::size_t n = ft ? ft->pairs.size() : 0;
  for (const auto& g : groups) n += g.physical;
  if (n == 0) return;
  fmt::format_to(w.out(), "$PhysicalNames\n{}\n", n);
  if (ft)
    for (std::size_t t = 0; t < ft->pairs.size(); ++t)
      fmt::format_to(w.out(), "{} {} \"{}\"\n", D - 1, t + 1, facet_tag_name(ft->pairs[t], ft->background));
  for (const auto& g : groups)
    if (g.physical) fmt::format_to(w.out(), "{} {} \"material_{}\"\n", D, g.tag, g.label);
  w.print("$EndPhysicalNames\n");
}

void mesh_format(BufferedOut& w, const char* version, bool binary) {
  fmt::format_to(w.out(), "$MeshFormat\n{} {} 8\n", version, binary ? 1 : 0);
  if (binary) {
    w.put(std::int32_t{1});  // lets readers detect the byte order
    w.print("\n");
  }
  w.print("$EndMeshFormat\n");
}

template <int D>
void write41(const Mesh<D>& mesh, const FacetTags<D>* ft, OutFile& f, bool binary) {
  constexpr int kType = D == 3 ? 4 : 2;
  constexpr int kFacetType = D == 3 ? 2 : 1;  // triangle, line
  const LabelBlocks blocks = group_by_label(mesh.labels);
  const std::vector<Group> groups = make_groups(mesh, blocks);
  const std::vector<Group> fgroups = make_facet_groups(mesh, ft);
  const std::size_t ng = groups.size(), nfg = fgroups.size(), np = mesh.points.size(), nc = mesh.cells.size();
  const std::size_t nf = ft ? ft->facets.size() : 0;
  // Node blocks: entity e < nfg is facet entity e, else volume entity e - nfg.
  const std::size_t ne = nfg + ng;
  auto entity_dim = [&](std::size_t e) { return e < nfg ? D - 1 : D; };
  auto entity_tag = [&](std::size_t e) { return e < nfg ? fgroups[e].tag : groups[e - nfg].tag; };

  // Node owner = first facet entity using it, else first volume entity using
  // it; unused nodes go to the first volume entity.
  std::vector<std::int32_t> owner(np, -1);
  for (std::size_t t = 0; t < nfg; ++t)
    for (std::size_t i = ft->begin[t]; i < ft->begin[t + 1]; ++i)
      for (const std::int32_t v : ft->facets[i])
        if (owner[static_cast<std::size_t>(v)] < 0) owner[static_cast<std::size_t>(v)] = static_cast<std::int32_t>(t);
  for (std::size_t k = 0; k < blocks.labels.size(); ++k)
    for (std::size_t i = blocks.begin[k]; i < blocks.begin[k + 1]; ++i)
      for (const std::int32_t v : mesh.cells[static_cast<std::size_t>(blocks.order[i])])
        if (owner[static_cast<std::size_t>(v)] < 0) owner[static_cast<std::size_t>(v)] = static_cast<std::int32_t>(nfg + k);
  std::vector<std::size_t> nbegin(ne + 1, 0);
  for (auto& o : owner) {
    if (o < 0) o = static_cast<std::int32_t>(nfg);
    ++nbegin[static_cast<std::size_t>(o) + 1];
  }
  for (std::size_t k = 0; k < ne; ++k) nbegin[k + 1] += nbegin[k];
  std::vector<std::int32_t> norder(np);
  {
    std::vector<std::size_t> next(nbegin.begin(), nbegin.end() - 1);
    for (std::size_t p = 0; p < np; ++p) norder[next[static_cast<std::size_t>(owner[p])]++] = static_cast<std::int32_t>(p);
  }
  std::size_t node_blocks = 0;
  for (std::size_t k = 0; k < ne; ++k) node_blocks += nbegin[k + 1] > nbegin[k];

  BufferedOut w(f);
  mesh_format(w, "4.1", binary);
  physical_names<D>(w, groups, ft);

  // $Entities: no points (nor curves in 3D); facet entities of dimension D-1
  // (no bounding entities), then one volume entity per group, bounded by the
  // facet entities of its label.
  w.print("$Entities\n");
  std::size_t counts[4] = {0, 0, 0, 0};
  counts[D] = ng;
  counts[D - 1] = nfg;
  auto entity = [&](const Group& g, const std::vector<std::int32_t>& bound) {
    if (binary) {
      w.put(g.tag);
      for (const double x : g.box) w.put(x);
      w.put(std::uint64_t(g.physical ? 1 : 0));
      if (g.physical) w.put(g.tag);
      w.put(std::uint64_t(bound.size()));
      for (const std::int32_t x : bound) w.put(x);
    } else {
      fmt::format_to(w.out(), "{} {} {} {} {} {} {} ", g.tag, g.box[0], g.box[1], g.box[2], g.box[3], g.box[4],
                     g.box[5]);
      if (g.physical) fmt::format_to(w.out(), "1 {} ", g.tag);
      else w.print("0 ");
      fmt::format_to(w.out(), "{}", bound.size());
      for (const std::int32_t x : bound) fmt::format_to(w.out(), " {}", x);
      w.print("\n");
    }
  };
  if (binary) {
    for (const std::size_t c : counts) w.put(std::uint64_t(c));
  } else {
    fmt::format_to(w.out(), "{} {} {} {}\n", counts[0], counts[1], counts[2], counts[3]);
  }
  for (const auto& g : fgroups) entity(g, {});
  for (const auto& g : groups) entity(g, g.physical ? bounding(ft, g.label) : std::vector<std::int32_t>{});
  if (binary) w.print("\n");
  w.print("$EndEntities\n");

  // $Nodes, one block per entity that owns nodes.
  w.print("$Nodes\n");
  const std::size_t min_tag = np ? 1 : 0, max_tag = np;
  if (binary) {
    for (const std::size_t v : {node_blocks, np, min_tag, max_tag}) w.put(std::uint64_t(v));
  } else {
    fmt::format_to(w.out(), "{} {} {} {}\n", node_blocks, np, min_tag, max_tag);
  }
  for (std::size_t k = 0; k < ne; ++k) {
    const std::size_t b = nbegin[k], e = nbegin[k + 1];
    if (b == e) continue;
    if (binary) {
      w.put(std::int32_t{entity_dim(k)});
      w.put(entity_tag(k));
      w.put(std::int32_t{0});
      w.put(std::uint64_t(e - b));
      w.flush();
      write_converted<std::uint64_t>(f, e - b, [&](std::size_t i) { return std::uint64_t(norder[b + i]) + 1; });
      write_converted<double>(f, (e - b) * 3, [&](std::size_t i) {
        return coord(mesh, static_cast<std::size_t>(norder[b + i / 3]), static_cast<int>(i % 3));
      });
    } else {
      fmt::format_to(w.out(), "{} {} 0 {}\n", entity_dim(k), entity_tag(k), e - b);
      for (std::size_t i = b; i < e; ++i) {
        fmt::format_to(w.out(), FMT_COMPILE("{}\n"), norder[i] + 1);
        w.maybe_flush();
      }
      for (std::size_t i = b; i < e; ++i) {
        const auto p = static_cast<std::size_t>(norder[i]);
        fmt::format_to(w.out(), FMT_COMPILE("{} {} {}\n"), coord(mesh, p, 0), coord(mesh, p, 1), coord(mesh, p, 2));
        w.maybe_flush();
      }
    }
  }
  if (binary) w.print("\n");
  w.print("$EndNodes\n");

  // $Elements, one block per label, then one per facet tag.
  w.print("$Elements\n");
  const std::size_t nb = blocks.labels.size();
  const std::size_t total = nc + nf;
  if (binary) {
    for (const std::size_t v : {nb + nfg, total, std::size_t(total ? 1 : 0), total}) w.put(std::uint64_t(v));
  } else {
    fmt::format_to(w.out(), "{} {} {} {}\n", nb + nfg, total, total ? 1 : 0, total);
  }
  for (std::size_t k = 0; k < nb; ++k) {
    const std::size_t b = blocks.begin[k], e = blocks.begin[k + 1];
    if (binary) {
      w.put(std::int32_t{D});
      w.put(groups[k].tag);
      w.put(std::int32_t{kType});
      w.put(std::uint64_t(e - b));
      w.flush();
      constexpr std::size_t R = D + 2;  // element tag + nodes
      write_converted<std::uint64_t>(f, (e - b) * R, [&](std::size_t i) {
        const auto c = static_cast<std::size_t>(blocks.order[b + i / R]);
        const std::size_t r = i % R;
        return r == 0 ? std::uint64_t(c) + 1 : std::uint64_t(mesh.cells[c][r - 1]) + 1;
      });
    } else {
      fmt::format_to(w.out(), "{} {} {} {}\n", D, groups[k].tag, kType, e - b);
      for (std::size_t i = b; i < e; ++i) {
        const auto c = static_cast<std::size_t>(blocks.order[i]);
        const auto& cell = mesh.cells[c];
        if constexpr (D == 3)
          fmt::format_to(w.out(), FMT_COMPILE("{} {} {} {} {}\n"), c + 1, cell[0] + 1, cell[1] + 1, cell[2] + 1,
                         cell[3] + 1);
        else
          fmt::format_to(w.out(), FMT_COMPILE("{} {} {} {}\n"), c + 1, cell[0] + 1, cell[1] + 1, cell[2] + 1);
        w.maybe_flush();
      }
    }
  }
  for (std::size_t t = 0; t < nfg; ++t) {
    const std::size_t b = ft->begin[t], e = ft->begin[t + 1];
    if (binary) {
      w.put(std::int32_t{D - 1});
      w.put(fgroups[t].tag);
      w.put(std::int32_t{kFacetType});
      w.put(std::uint64_t(e - b));
      w.flush();
      constexpr std::size_t R = D + 1;  // element tag + nodes
      write_converted<std::uint64_t>(f, (e - b) * R, [&](std::size_t i) {
        const std::size_t j = b + i / R, r = i % R;
        return r == 0 ? std::uint64_t(nc + j) + 1 : std::uint64_t(ft->facets[j][r - 1]) + 1;
      });
    } else {
      fmt::format_to(w.out(), "{} {} {} {}\n", D - 1, fgroups[t].tag, kFacetType, e - b);
      for (std::size_t j = b; j < e; ++j) {
        const auto& v = ft->facets[j];
        if constexpr (D == 3)
          fmt::format_to(w.out(), FMT_COMPILE("{} {} {} {}\n"), nc + j + 1, v[0] + 1, v[1] + 1, v[2] + 1);
        else
          fmt::format_to(w.out(), FMT_COMPILE("{} {} {}\n"), nc + j + 1, v[0] + 1, v[1] + 1);
        w.maybe_flush();
      }
    }
  }
  if (binary) w.print("\n");
  w.print("$EndElements\n");
  w.flush();
}

template <int D>
void write22(const Mesh<D>& mesh, const FacetTags<D>* ft, OutFile& f, bool binary) {
  constexpr int kType = D == 3 ? 4 : 2;
  constexpr int kFacetType = D == 3 ? 2 : 1;  // triangle, line
  const LabelBlocks blocks = group_by_label(mesh.labels);
  const std::vector<Group> groups = make_groups(mesh, blocks);
  const std::size_t np = mesh.points.size(), nc = mesh.cells.size();
  const std::size_t nf = ft ? ft->facets.size() : 0;
  std::vector<std::int32_t> cell_tag(nc);
  for (std::size_t k = 0; k < blocks.labels.size(); ++k)
    for (std::size_t i = blocks.begin[k]; i < blocks.begin[k + 1]; ++i)
      cell_tag[static_cast<std::size_t>(blocks.order[i])] = groups[k].tag;

  BufferedOut w(f);
  mesh_format(w, "2.2", binary);
  physical_names<D>(w, groups, ft);
  fmt::format_to(w.out(), "$Nodes\n{}\n", np);
  if (binary) {
    for (std::size_t p = 0; p < np; ++p) {
      w.put(static_cast<std::int32_t>(p + 1));
      for (int a = 0; a < 3; ++a) w.put(coord(mesh, p, a));
      w.maybe_flush();
    }
    w.print("\n");
  } else {
    for (std::size_t p = 0; p < np; ++p) {
      fmt::format_to(w.out(), FMT_COMPILE("{} {} {} {}\n"), p + 1, coord(mesh, p, 0), coord(mesh, p, 1),
                     coord(mesh, p, 2));
      w.maybe_flush();
    }
  }
  fmt::format_to(w.out(), "$EndNodes\n$Elements\n{}\n", nc + nf);
  if (binary) {
    if (nc) {
      w.put(std::int32_t{kType});
      w.put(static_cast<std::int32_t>(nc));
      w.put(std::int32_t{2});  // tags: physical, elementary
    }
    w.flush();
    constexpr std::size_t R = D + 4;  // id, 2 tags, nodes
    write_converted<std::int32_t>(f, nc * R, [&](std::size_t i) {
      const std::size_t c = i / R, r = i % R;
      if (r == 0) return static_cast<std::int32_t>(c + 1);
      if (r <= 2) return cell_tag[c];
      return mesh.cells[c][r - 3] + 1;
    });
    if (nf) {
      w.put(std::int32_t{kFacetType});
      w.put(static_cast<std::int32_t>(nf));
      w.put(std::int32_t{2});
      w.flush();
      constexpr std::size_t RF = D + 3;  // id, 2 tags, nodes
      write_converted<std::int32_t>(f, nf * RF, [&](std::size_t i) {
        const std::size_t j = i / RF, r = i % RF;
        if (r == 0) return static_cast<std::int32_t>(nc + j + 1);
        if (r <= 2) return ft->tags[j];
        return ft->facets[j][r - 3] + 1;
      });
    }
    w.print("\n");
  } else {
    for (std::size_t c = 0; c < nc; ++c) {
      const auto& cell = mesh.cells[c];
      const std::int32_t t = cell_tag[c];
      if constexpr (D == 3)
        fmt::format_to(w.out(), FMT_COMPILE("{} 4 2 {} {} {} {} {} {}\n"), c + 1, t, t, cell[0] + 1, cell[1] + 1,
                       cell[2] + 1, cell[3] + 1);
      else
        fmt::format_to(w.out(), FMT_COMPILE("{} 2 2 {} {} {} {} {}\n"), c + 1, t, t, cell[0] + 1, cell[1] + 1,
                       cell[2] + 1);
      w.maybe_flush();
    }
    for (std::size_t j = 0; j < nf; ++j) {
      const auto& v = ft->facets[j];
      const std::int32_t t = ft->tags[j];
      if constexpr (D == 3)
        fmt::format_to(w.out(), FMT_COMPILE("{} 2 2 {} {} {} {} {}\n"), nc + j + 1, t, t, v[0] + 1, v[1] + 1, v[2] + 1);
      else
        fmt::format_to(w.out(), FMT_COMPILE("{} 1 2 {} {} {} {}\n"), nc + j + 1, t, t, v[0] + 1, v[1] + 1);
      w.maybe_flush();
    }
  }
  w.print("$EndElements\n");
  w.flush();
}

}  // namespace

template <int D>
void write_msh(const Mesh<D>& mesh, const FacetTags<D>* facets, const std::string& path,
               const MeshWriteOptions& options) {
  OutFile f(path);
  if (options.msh_version == 22) write22(mesh, facets, f, options.msh_binary);
  else write41(mesh, facets, f, options.msh_binary);
  f.close();
}

template void write_msh<2>(const Mesh<2>&, const FacetTags<2>*, const std::string&, const MeshWriteOptions&);
template void write_msh<3>(const Mesh<3>&, const FacetTags<3>*, const std::string&, const MeshWriteOptions&);

}  // namespace hord::io
