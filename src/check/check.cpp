// `hord check`: validity, quality, fidelity and topology of a mesh against its image.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <map>

#include "check/boundary_elements.hpp"
#include "check/edge_lengths.hpp"
#include "check/fidelity_reference.hpp"
#include "check/hausdorff.hpp"
#include "check/quality.hpp"
#include "check/validity.hpp"
#include "hord/check.hpp"
#include "hord/error.hpp"
#include "hord/iso_grid.hpp"

namespace hord {

namespace {
constexpr double kMaxVoxelsFromImage = 1 << 19;  // |u| bound for exact predicates
}  // namespace

namespace {

struct Stopwatch {
  std::chrono::steady_clock::time_point t = std::chrono::steady_clock::now();
  double lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - t).count();
    t = now;
    return s;
  }
};

template <int D>
double determinant(const std::array<double, D * D>& m) {
  if constexpr (D == 2)
    return m[0] * m[3] - m[1] * m[2];
  else
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
}

template <int D>
std::string grid_text(const IVec<D>& d) {
  return D == 3 ? fmt::format("{}x{}x{}", d[0], d[1], d[D - 1]) : fmt::format("{}x{}", d[0], d[D - 1]);
}

}  // namespace

template <int D>
CheckReport check_mesh(const LabelImage<D>& image, const Mesh<D>& mesh, const CheckOptions& opt) {
  CheckReport rep;
  rep.dim = D;
  Stopwatch sw;
  auto progress = [&](const char* stage, double f) {
    if (opt.progress) opt.progress(stage, f);
  };
  if (mesh.labels.size() != mesh.cells.size())
    throw Failure(fmt::format("mesh has {} cells but {} labels", mesh.cells.size(), mesh.labels.size()));
  for (std::size_t c = 0; c < mesh.cells.size(); ++c)
    for (auto v : mesh.cells[c])
      if (v < 0 || static_cast<std::size_t>(v) >= mesh.points.size())
        throw Failure(fmt::format("mesh cell {} refers to point {} of {}", c, v, mesh.points.size()));

  // u-space is the isotropic grid's: identical for both reference modes.
  const IsoGrid<D> iso = make_iso_grid(image);
  const bool native = opt.native || iso.identity;
  // The native voxels as a grid: the same topology, fewer cells.
  const IsoGrid<D> voxels = native_grid(iso);
  rep.reference = native ? fmt::format("native voxels {} ({} voxel units of {:g})", grid_text<D>(image.dims),
                                       iso.identity ? "isotropic," : "anisotropic,", iso.cell)
                         : fmt::format("isotropic grid {} of cell {:g} (nearest-neighbour from {}; --resampled)",
                                       grid_text<D>(iso.dims), iso.cell, grid_text<D>(image.dims));

  // Mesh in u-space; snapped to the 1/1024 lattice when every point is within 1e-6 of it.
  detail::MeshGeometry<D> g;
  g.mesh = &mesh;
  g.u.resize(mesh.points.size());
  g.iu.resize(mesh.points.size());
  bool lattice = true;
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    g.u[i] = iso.world_to_u(mesh.points[i]);
    for (int a = 0; a < D; ++a) {
      const double s = g.u[i][a] * detail::kLatticeDenominator;
      if (!std::isfinite(s)) throw Failure(fmt::format("mesh point {} has a non-finite coordinate", i));
      // The exact predicates take coordinates below 2^40 units of 2^-20 voxel
      // (validity.hpp); a point 2^19 voxels away is not a mesh of this image
      // (and would overflow them: found by fuzz_check).
      if (!(std::abs(g.u[i][a]) < kMaxVoxelsFromImage))
        throw Failure(fmt::format("mesh point {} lies {:.3g} voxels from the image, beyond the {} voxels hord check "
                                  "can measure exactly (not a mesh of this image?)",
                                  i, std::abs(g.u[i][a]), kMaxVoxelsFromImage));
      if (std::abs(s - std::round(s)) > 1e-6 * detail::kLatticeDenominator) lattice = false;
    }
  }
  if (lattice)
    for (auto& p : g.u)
      for (auto& x : p) x = std::round(x * detail::kLatticeDenominator) / detail::kLatticeDenominator;
  for (std::size_t i = 0; i < g.u.size(); ++i)
    for (int a = 0; a < D; ++a) g.iu[i][a] = std::llround(g.u[i][a] * detail::kPredicateScale);
  g.lattice = lattice;
  g.handedness = determinant<D>(image.frame.direction) < 0 ? -1 : 1;
  progress("adjacency", 0.0);
  g.incidence = vertex_cells<D>(mesh.points.size(), mesh.cells);
  g.neighbors = facet_neighbors<D>(mesh.points.size(), mesh.cells, &g.incidence);
  rep.seconds.emplace_back("adjacency", sw.lap());

  progress("validity", 0.0);
  rep.validity = detail::mesh_validity(g, opt.background, std::pow(iso.cell, D));
  {
    double voxel_volume = 1;
    for (int a = 0; a < D; ++a) voxel_volume *= native ? image.frame.spacing[a] : iso.cell;
    std::vector<std::int64_t> counts(kMaxLabel + 1, 0);  // flat: one pass over up to 10^8 voxels
    std::vector<Label> storage;
    for (Label l : native ? image.labels : detail::grid_labels(iso, storage)) ++counts[l];
    std::map<std::int32_t, MaterialVolume> vols;
    for (const auto& v : rep.validity.volumes) vols[v.label] = v;
    for (int l = 0; l <= kMaxLabel; ++l) {
      if (l == opt.background || counts[static_cast<std::size_t>(l)] == 0) continue;
      vols[l].label = l;
      vols[l].image = static_cast<double>(counts[static_cast<std::size_t>(l)]) * voxel_volume;
    }
    rep.validity.volumes.clear();
    for (const auto& [l, v] : vols) rep.validity.volumes.push_back(v);
  }
  rep.seconds.emplace_back("validity", sw.lap());

  progress("quality", 0.0);
  rep.quality = detail::mesh_quality(mesh);
  rep.edges = detail::edge_lengths<D>(g.u, mesh.points, mesh.cells, iso.cell);
  rep.seconds.emplace_back("quality", sw.lap());

  // The fidelity reference: hord mesh's refinement's when it has one on the
  // native voxels, else made here once, for the topology's image faces too.
  const detail::FidelityReference<D>* given = nullptr;
  if constexpr (D == 2) given = opt.reference_2d;
  else given = opt.reference_3d;
  std::optional<detail::FidelityReference<D>> built;
  auto reference = [&]() -> const detail::FidelityReference<D>& {
    if (given && given->native && native) return *given;
    if (!built) built = detail::fidelity_reference(iso, static_cast<Label>(opt.background), native);
    return *built;
  };

  if (opt.topology) {
    progress("topology", 0.0);
    const bool known = opt.image_topology && opt.image_topology->background == opt.background;
    // On the native voxels the reference's faces are those of `voxels`.
    const auto* faces = !known && opt.fidelity && native ? &reference().faces : nullptr;
    rep.image_topology = known ? *opt.image_topology : detail::image_topology(voxels, static_cast<Label>(opt.background), faces);
    rep.mesh_topology = mesh_topology(mesh, opt.background, &g.incidence, &g.neighbors);
    rep.topology_mismatches = compare_topology(rep.image_topology, rep.mesh_topology);
    rep.topology_measured = true;
    rep.seconds.emplace_back("topology", sw.lap());
  }

  if (opt.fidelity) {
    progress("fidelity", 0.0);
    const detail::FidelityReference<D>& ref = reference();
    std::vector<char> use(mesh.cells.size(), 1);
    for (std::size_t c = 0; c < mesh.cells.size(); ++c) use[c] = mesh.labels[c] != opt.background;
    const auto facets = detail::mesh_boundary_facets(mesh, g.neighbors, use, opt.background);
    detail::HausdorffInput<D> in;
    in.grid = &ref.grid;
    in.scale = ref.scale;
    in.faces = &ref.faces;
    in.points = &g.u;
    in.facets = &facets;
    in.ipoints = &g.iu;
    // Rounding to 2^-20 moves a point by at most sqrt(D) * 2^-21; twice that bounds the error of a pair.
    in.pair_slack = lattice ? 0.0 : 2.0 * std::sqrt(double(D)) * 0.5 / detail::kPredicateScale;
    in.background = static_cast<Label>(opt.background);
    in.tolerance = opt.tolerance;
    rep.fidelity.tolerance = opt.tolerance;
    rep.fidelity.voxel = iso.cell;
    rep.fidelity.materials = detail::hausdorff_per_material(in);
    auto to_world = [&](DirectedDistance& d) {
      Vec<D> u{};
      for (int a = 0; a < D; ++a) u[a] = d.where[static_cast<std::size_t>(a)];
      const auto w = iso.u_to_world(u);
      d.where = {};
      for (int a = 0; a < D; ++a) d.where[static_cast<std::size_t>(a)] = w[a];
    };
    auto worse = [](const DirectedDistance& x, const DirectedDistance& y) {
      if (!y.defined) return false;
      if (!x.defined) return true;
      return y.hi > x.hi || (y.hi == x.hi && y.lo > x.lo);
    };
    rep.fidelity.worst_mesh_to_image.defined = rep.fidelity.worst_image_to_mesh.defined = false;
    for (auto& m : rep.fidelity.materials) {
      to_world(m.mesh_to_image);
      to_world(m.image_to_mesh);
      if (worse(rep.fidelity.worst_mesh_to_image, m.mesh_to_image)) rep.fidelity.worst_mesh_to_image = m.mesh_to_image;
      if (worse(rep.fidelity.worst_image_to_mesh, m.image_to_mesh)) rep.fidelity.worst_image_to_mesh = m.image_to_mesh;
    }
    rep.fidelity_measured = true;
    rep.seconds.emplace_back("fidelity", sw.lap());
  }

  // Verdict: only when bounds were requested.
  rep.bounds_requested = opt.angle || opt.h_im || opt.h_mi || opt.max_edge;
  if (rep.bounds_requested) {
    auto& f = rep.failures;
    const auto& v = rep.validity;
    if (!v.valid())
      f.push_back(fmt::format("invalid mesh: {} inverted, {} degenerate, {} with a repeated point, {} duplicate, {} "
                              "facets shared by 3+ cells, {} folded, {} cracks, {} boundary intersections",
                              v.inverted, v.degenerate, v.repeated_vertex, v.duplicate_cells, v.nonmanifold_facets,
                              v.folded_facets, v.cracks, v.boundary_intersections));
    for (const auto& m : rep.topology_mismatches) f.push_back("topology: " + m);
    if (opt.angle && rep.quality.min_angle < *opt.angle)
      f.push_back(fmt::format("quality: minimum {} angle {:.3f}° below the bound {:g}°", D == 3 ? "dihedral" : "",
                              rep.quality.min_angle, *opt.angle));
    const double unit = opt.mm ? iso.cell : 1.0;
    // Lengths are computed in floating point from the written coordinates: a
    // relative 1e-9 absorbs their rounding (an edge exactly at the bound).
    if (opt.max_edge && rep.edges.max_voxels > *opt.max_edge / unit * (1 + 1e-9))
      f.push_back(fmt::format("size: longest edge {:.4f} voxels ({:.4g} world units) exceeds the bound {:g} {}",
                              rep.edges.max_voxels, rep.edges.max_world, *opt.max_edge,
                              opt.mm ? "(world units)" : "voxels"));
    auto bound = [&](const std::optional<double>& b, const DirectedDistance& d, std::int32_t label, const char* what) {
      if (!b || !d.defined) return;
      const double lim = *b / unit;  // in voxels
      if (d.infinite || d.hi > lim + opt.tolerance)
        f.push_back(fmt::format("fidelity: material {} {} = {} voxels exceeds the bound {:g} {}", label, what,
                                d.infinite ? std::string("infinite (missing in one of them)")
                                           : fmt::format("[{:.4f}, {:.4f}]", d.lo, d.hi),
                                *b, opt.mm ? "(world units)" : "voxels"));
    };
    for (const auto& m : rep.fidelity.materials) {
      bound(opt.h_mi, m.mesh_to_image, m.label, "h(M,I)");
      bound(opt.h_im, m.image_to_mesh, m.label, "h(I,M)");
    }
    if ((opt.h_im || opt.h_mi) && !rep.fidelity_measured) f.push_back("fidelity: bound requested but not measured");
  }
  return rep;
}

template CheckReport check_mesh(const LabelImage<2>&, const Mesh<2>&, const CheckOptions&);
template CheckReport check_mesh(const LabelImage<3>&, const Mesh<3>&, const CheckOptions&);

}  // namespace hord
