#include "surface/refine_2d.hpp"

#include <chrono>
#include <map>
#include <set>

#include "check/boundary_elements.hpp"
#include "fill/fill_2d.hpp"
#include "hord/error.hpp"
#include "hord/mesh_adjacency.hpp"
#include "hord/topology.hpp"
#include "surface/fidelity_feasibility.hpp"
#include "surface/fidelity_splits.hpp"
#include "surface/size_splits.hpp"
#include "surface/verification_splits.hpp"
#include "surface/place_root.hpp"

namespace hord::surface {

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// Is the boundary of label L pinched at pixel corner q (two L pixels touching
// only there)?
bool image_pinch(const RootedGrid<2>& g, Label L, const Point<2>& q) {
  const bool p00 = g.at({q[0] - 1, q[1] - 1}) == L, p10 = g.at({q[0], q[1] - 1}) == L;
  const bool p01 = g.at({q[0] - 1, q[1]}) == L, p11 = g.at({q[0], q[1]}) == L;
  return p00 == p11 && p10 == p01 && p00 != p10;
}

// Compares the filled mesh's topology with the image's; marks the leaves
// around every vertex where a mismatched material's boundary is singular in
// one and not the other (else every leaf carrying that material's boundary).
std::size_t topology_splits(const Refined2& rf, const TopologyInvariants& image_topo, std::vector<char>& split) {
  const fill::LatticeTris lt = fill::fill_quadtree(rf.tree, rf.analysis, rf.rooted.background, false);
  Mesh<2> m;
  m.points.resize(lt.points.size());
  for (std::size_t i = 0; i < lt.points.size(); ++i) m.points[i] = {double(lt.points[i][0]), double(lt.points[i][1])};
  m.cells = lt.tris;
  m.labels.assign(lt.labels.begin(), lt.labels.end());
  const VertexCells vc = vertex_cells<2>(m.points.size(), m.cells);
  const auto nb = facet_neighbors<2>(m.points.size(), m.cells, &vc);
  const TopologyInvariants mt = mesh_topology(m, rf.rooted.background, &vc, &nb);
  if (compare_topology(image_topo, mt).empty()) return 0;
  std::set<std::int32_t> bad = mismatched_labels(image_topo, mt);
  bad.erase(rf.rooted.background);
  std::vector<octree::Lattice<2>> points;
  for (auto L : bad) {
    std::vector<int> degree(m.points.size(), 0);
    for (std::size_t c = 0; c < m.cells.size(); ++c) {
      if (m.labels[c] != L) continue;
      for (int f = 0; f < 3; ++f) {
        const std::int32_t n = nb[c * 3 + static_cast<std::size_t>(f)];
        if (n >= 0 && m.labels[static_cast<std::size_t>(n)] == L) continue;
        for (int k : kOutwardFacets<2>[static_cast<std::size_t>(f)]) ++degree[static_cast<std::size_t>(m.cells[c][static_cast<std::size_t>(k)])];
      }
    }
    for (std::size_t v = 0; v < m.points.size(); ++v) {
      const bool singular = degree[v] != 0 && degree[v] != 2;
      const auto& p = lt.points[v];
      const bool corner = p[0] % 2 == 0 && p[1] % 2 == 0;
      const bool in_image = corner && image_pinch(rf.rooted, static_cast<Label>(L), {p[0] / 2, p[1] / 2});
      if (singular != in_image) points.push_back(p);
    }
  }
  return split_around<2>(rf.tree, points, rf.analysis.leaf_labels, rf.surface.sides, rf.surface.owners, bad, split);
}

}  // namespace

Refined2 refine_2d(const IsoGrid<2>& grid, const RefineOptions& opt) {
  Refined2 rf;
  rf.grid = &grid;
  int root_level = 0;
  double t0 = now();
  rf.rooted = place_root<2>(grid, opt.background, std::max(opt.h_im, opt.h_mi) + 1.0, &root_level);
  octree::LabelPyramid<2> pyramid(rf.rooted, root_level);
  require_reachable_bounds(grid, opt.h_im, opt.h_mi, opt.background, opt.world_unit);
  rf.reference = detail::fidelity_reference(grid, opt.background, opt.native);
  const auto& ref = rf.reference;
  // The reference's faces are the native voxels' when it is measured on them.
  rf.image_topology = detail::image_topology(native_grid(grid), opt.background,
                                             rf.reference.grid.identity ? &rf.reference.faces : nullptr);
  const TopologyInvariants& image_topo = rf.image_topology;
  rf.stats.seconds.emplace_back("setup", now() - t0);
  rf.tree = octree::make_root<2>(root_level);
  {
    const auto [materials, balance] = presplit_materials(rf.tree, pyramid);
    rf.stats.material_splits += materials;
    rf.stats.balance_splits += balance;
  }
  {
    const auto [sized, balance] = presplit_size(rf.tree, pyramid, opt.max_leaf_level, opt.background, opt.bound_background);
    rf.stats.size_splits += sized;
    rf.stats.balance_splits += balance;
  }
  double t_analysis = 0, t_fidelity = 0, t_verify = 0;
  auto split_and_balance = [&](const std::vector<char>& split) {
    rf.tree = octree::split_leaves(rf.tree, split);
    rf.stats.balance_splits += static_cast<std::int64_t>(octree::balance(rf.tree));
  };
  for (rf.stats.rounds = 1; rf.stats.rounds <= opt.max_rounds; ++rf.stats.rounds) {
    if (opt.progress) opt.progress("quadtree", std::min(0.95, rf.stats.rounds / 30.0));
    double t = now();
    rf.analysis = analyse_2d(rf.tree, rf.rooted, pyramid);
    t_analysis += now() - t;
    const auto& r = rf.analysis.reasons;
    auto& acc = rf.stats.reasons;
    acc.materials += r.materials, acc.manifold += r.manifold, acc.faces += r.sides, acc.cycle += r.arcs;
    if (const std::size_t n = rf.analysis.splits()) {
      rf.stats.topology_splits += static_cast<std::int64_t>(n);
      split_and_balance(rf.analysis.split);
      continue;
    }
    rf.surface = build_surface_2d(rf.tree, rf.analysis);
    t = now();
    std::vector<char> split(rf.tree.size(), 0);
    FidelityInput<2> in;
    in.ref = &ref;
    in.rooted = &rf.rooted;
    in.tree = &rf.tree;
    in.points = &rf.surface.points;
    in.facets = &rf.surface.segments;
    in.sides = &rf.surface.sides;
    in.owners = &rf.surface.owners;
    in.h_im = opt.h_im, in.h_mi = opt.h_mi, in.tolerance = opt.certify_tolerance;
    in.background = opt.background;
    const FidelityVerdict fv = fidelity_splits<2>(in, split);
    t_fidelity += now() - t;
    std::size_t m = 0;
    for (char c : split) m += c != 0;
    if (fv.violations > 0 && m == 0) throw Failure(unreachable_bound_message(grid, opt.h_im, opt.h_mi, opt.world_unit));
    if (m) {
      rf.stats.fidelity_splits += static_cast<std::int64_t>(m);
      split_and_balance(split);
      continue;
    }
    if (!opt.verify_topology) break;
    t = now();
    const std::size_t culprits = topology_splits(rf, image_topo, split);
    t_verify += now() - t;
    if (!culprits) break;
    rf.stats.verification_splits += static_cast<std::int64_t>(culprits);
    split_and_balance(split);
  }
  if (rf.stats.rounds > opt.max_rounds) throw Failure("quadtree refinement did not converge");
  rf.stats.seconds.emplace_back("analysis", t_analysis);
  rf.stats.seconds.emplace_back("fidelity", t_fidelity);
  rf.stats.seconds.emplace_back("verify", t_verify);
  return rf;
}

}  // namespace hord::surface
