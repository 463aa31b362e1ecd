#include "surface/refine.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <map>

#include "check/boundary_elements.hpp"
#include "check/distance_engine.hpp"
#include "surface/fidelity_feasibility.hpp"
#include "surface/fidelity_splits.hpp"
#include "surface/size_splits.hpp"
#include "util/peak_memory.hpp"
#include "surface/verification_splits.hpp"
#include "check/validity.hpp"
#include "fill/fill.hpp"
#include "hord/error.hpp"
#include "hord/mesh_adjacency.hpp"
#include "hord/topology.hpp"
#include <functional>
#include <set>

namespace hord::surface {

namespace {
double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
// HORD_DEBUG or HORD_MEMORY: the process's memory at a step of the loop (for the cost model).
void debug_memory(const char* step) {
  if (std::getenv("HORD_DEBUG") || std::getenv("HORD_MEMORY"))
    fmt::print(stderr, "  memory after {}: {:.0f} MB now, {:.0f} MB peak\n", step, static_cast<double>(current_rss_kb()) / 1024.0,
               static_cast<double>(peak_rss_kb()) / 1024.0);
}
}  // namespace

Vec<3> lattice_to_u(const RootedGrid<3>& g, const Lattice<3>& p) { return g.to_u(p); }

namespace {

FidelityVerdict fidelity_splits(const Refined& rf, const detail::FidelityReference<3>& ref, const RefineOptions& opt,
                                std::vector<char>& split, FidelityMemo<3>* memo) {
  FidelityInput<3> in;
  in.ref = &ref;
  in.rooted = &rf.rooted;
  in.tree = &rf.tree;
  in.points = &rf.surface.points;
  in.facets = &rf.surface.tris;
  in.sides = &rf.surface.sides;
  in.owners = &rf.surface.owners;
  in.h_im = opt.h_im, in.h_mi = opt.h_mi, in.tolerance = opt.certify_tolerance;
  in.background = opt.background;
  in.memo = memo;
  return surface::fidelity_splits<3>(in, split);
}

}  // namespace

namespace {

std::vector<std::uint32_t> active_from(const LinearTree<3>& now, const std::vector<char>& fresh) {
  std::vector<char> act(now.size(), 0);
  // In parallel: every writer stores the same 1, atomically.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, now.size(), 1024), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      if (fresh[i]) octree::for_each_touching(now, i, [&](std::size_t k) { __atomic_store_n(&act[k], 1, __ATOMIC_RELAXED); });
  });
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < now.size(); ++i)
    if (act[i]) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

std::vector<LabelSet> labels_of(const LinearTree<3>& t, const octree::LabelPyramid<3>& pyramid) {
  std::vector<LabelSet> ls(t.size());
  tbb::parallel_for(std::size_t(0), t.size(), [&](std::size_t i) { ls[i] = pyramid.query(t.anchor(i), t.levels[i]); });
  return ls;
}

}  // namespace

namespace {

// Is the boundary of material L singular (its link not one cycle) at lattice
// point p (half-voxel coordinates, even = a voxel corner), in the image?
bool image_singular(const RootedGrid<3>& g, Label L, const octree::Lattice<3>& p) {
  const octree::Point<3> v{p[0] / 2, p[1] / 2, p[2] / 2};  // voxel corner
  // The 12 voxel faces at v: normal to axis a, between voxels v + o - e_a and v + o.
  std::vector<std::pair<std::int64_t, std::int64_t>> link;
  auto id = [](int dx, int dy, int dz) { return static_cast<std::int64_t>((dx + 1) + 3 * ((dy + 1) + 3 * (dz + 1))); };
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    for (int ob = -1; ob <= 0; ++ob)
      for (int oc = -1; oc <= 0; ++oc) {
        octree::Point<3> hi = v;
        hi[b] += ob, hi[c] += oc;
        octree::Point<3> lo = hi;
        lo[a] -= 1;
        if ((g.at(lo) == L) == (g.at(hi) == L)) continue;
        // The quad has v as a corner; its two neighbours of v along b and c.
        int d1[3] = {0, 0, 0}, d2[3] = {0, 0, 0};
        d1[b] = ob == 0 ? 1 : -1;
        d2[c] = oc == 0 ? 1 : -1;
        link.emplace_back(id(d1[0], d1[1], d1[2]), id(d2[0], d2[1], d2[2]));
      }
  }
  if (link.empty()) return false;
  std::map<std::int64_t, int> deg;
  for (const auto& [x, y] : link) ++deg[x], ++deg[y];
  for (const auto& [x, d] : deg)
    if (d != 2) return true;
  // One cycle: as many edges as vertices and connected.
  std::map<std::int64_t, std::int64_t> parent;
  for (const auto& [x, d] : deg) parent[x] = x;
  std::function<std::int64_t(std::int64_t)> find = [&](std::int64_t x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  for (const auto& [x, y] : link) parent[find(x)] = find(y);
  const auto r = find(deg.begin()->first);
  for (const auto& [x, d] : deg)
    if (find(x) != r) return true;
  return false;
}

// Compares the topology of the filled mesh with the image's; marks for
// splitting the leaves around every point where a mismatched material's
// boundary is singular in one and not in the other. Returns how many leaves.
std::size_t topology_splits(const Refined& rf, const TopologyInvariants& image_topo, std::vector<char>& split,
                            fill::LatticeTets* matched) {
  const double t0 = now();
  fill::LatticeTets lt = fill::fill_octree(rf.tree, rf.analysis, rf.rooted.background, false, rf.fill_max_edge);
  const double t1 = now();
  // The fill's arrays move into the mesh (this is refinement's peak: the whole
  // filled mesh with its adjacency).
  Mesh<3> m;
  m.points.resize(lt.points.size());
  for (std::size_t i = 0; i < lt.points.size(); ++i) m.points[i] = {double(lt.points[i][0]), double(lt.points[i][1]), double(lt.points[i][2])};
  m.cells = std::move(lt.tets);
  m.labels.assign(lt.labels.begin(), lt.labels.end());
  VertexCells vc = vertex_cells<3>(m.points.size(), m.cells);
  const double t1b = now();
  const auto nb = facet_neighbors<3>(m.points.size(), m.cells, &vc);
  const double t2 = now();
  const TopologyInvariants mt = mesh_topology(m, rf.rooted.background, std::move(vc), nb);  // frees vc
  if (std::getenv("HORD_DEBUG"))
    fmt::print(stderr, "  topology verification: fill {:.2f}s, adjacency {:.2f}s (incidence {:.2f}s), invariants {:.2f}s\n", t1 - t0, t2 - t1, t1b - t1, now() - t2);
  if (compare_topology(image_topo, mt).empty()) {
    // This is the final fill (without the background): the pipeline keeps it.
    lt.tets = std::move(m.cells);
    *matched = std::move(lt);
    return 0;
  }
  std::set<std::int32_t> bad = mismatched_labels(image_topo, mt);
  bad.erase(rf.rooted.background);
  // Per bad material: vertices where its boundary complex is singular in the mesh.
  std::vector<octree::Lattice<3>> points;
  const std::size_t np = m.points.size();
  for (auto L : bad) {
    std::vector<std::vector<std::pair<std::int32_t, std::int32_t>>> link(np);
    for (std::size_t c = 0; c < m.cells.size(); ++c) {
      if (m.labels[c] != L) continue;
      for (int f = 0; f < 4; ++f) {
        const std::int32_t n = nb[c * 4 + static_cast<std::size_t>(f)];
        if (n >= 0 && m.labels[static_cast<std::size_t>(n)] == L) continue;
        const auto& F = kOutwardFacets<3>[static_cast<std::size_t>(f)];
        const std::int32_t v[3] = {m.cells[c][static_cast<std::size_t>(F[0])], m.cells[c][static_cast<std::size_t>(F[1])], m.cells[c][static_cast<std::size_t>(F[2])]};
        for (int k = 0; k < 3; ++k) link[static_cast<std::size_t>(v[k])].emplace_back(v[(k + 1) % 3], v[(k + 2) % 3]);
      }
    }
    for (std::size_t v = 0; v < np; ++v) {
      if (link[v].empty()) continue;
      std::map<std::int32_t, int> deg;
      for (const auto& [x, y] : link[v]) ++deg[x], ++deg[y];
      bool singular = false;
      for (const auto& [x, d] : deg) singular |= d != 2;
      if (!singular) {
        std::map<std::int32_t, std::int32_t> parent;
        for (const auto& [x, d] : deg) parent[x] = x;
        std::function<std::int32_t(std::int32_t)> find = [&](std::int32_t x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
        for (const auto& [x, y] : link[v]) parent[find(x)] = find(y);
        const auto r = find(deg.begin()->first);
        for (const auto& [x, d] : deg) singular |= find(x) != r;
      }
      const auto& p = lt.points[v];
      const bool lattice = p[0] % 2 == 0 && p[1] % 2 == 0 && p[2] % 2 == 0;
      const bool in_image = lattice && image_singular(rf.rooted, static_cast<Label>(L), p);
      if (singular != in_image) points.push_back(p);
    }
  }
  return split_around<3>(rf.tree, points, rf.analysis.leaf_labels, rf.surface.sides, rf.surface.owners, bad, split);
}

}  // namespace

Refined refine(const IsoGrid<3>& grid, const RefineOptions& opt) {
  Refined rf;
  rf.grid = &grid;
  rf.fill_max_edge = opt.max_edge;
  int root_level = 0;
  double t0 = now();
  rf.rooted = place_root(grid, opt.background, std::max(opt.h_im, opt.h_mi) + 1.0, &root_level);
  octree::LabelPyramid<3> pyramid(rf.rooted, root_level);
  require_reachable_bounds(grid, opt.h_im, opt.h_mi, opt.background, opt.world_unit);
  rf.reference = detail::fidelity_reference(grid, opt.background, opt.native);
  const auto& ref = rf.reference;
  rf.stats.seconds.emplace_back("setup", now() - t0);
  debug_memory("setup");
  t0 = now();
  rf.tree = octree::make_root<3>(root_level);
  // Materials first: cheap, and most early splits are for it.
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
  rf.stats.seconds.emplace_back("presplit", now() - t0);
  t0 = now();
  double t_analysis = 0, t_surface = 0, t_fidelity = 0, t_verify = 0;
  FidelityMemo<3> fidelity_memo;  // what the last fidelity round proved
  // The reference's faces are the native voxels' when it is measured on them.
  rf.image_topology = detail::image_topology(native_grid(grid), opt.background,
                                             rf.reference.grid.identity ? &rf.reference.faces : nullptr);
  const TopologyInvariants& image_topo = rf.image_topology;
  rf.stats.seconds.emplace_back("image topology", now() - t0);
  // Rounds: analyse the active leaves (all at first; then those whose
  // neighbourhood changed), split, balance; when nothing splits, build the
  // surface from a full analysis and check fidelity, which may split again.
  std::vector<std::uint32_t> active(rf.tree.size());
  for (std::size_t i = 0; i < active.size(); ++i) active[i] = static_cast<std::uint32_t>(i);
  double t_split = 0;
  std::vector<char> voxels_ok(rf.tree.size(), 0);  // per leaf: passed its voxel-only conditions
  octree::LinearTree<3> analysed_tree;  // the tree of rf.analysis
  bool edges_released = false;          // rf.analysis has no edges: it cannot be updated
  std::int64_t last_fidelity_splits = -1;  // leaves the last fidelity round split (-1: none yet)
  std::vector<LabelSet> ls = labels_of(rf.tree, pyramid);  // per leaf, carried over splits
  auto split_and_balance = [&](const std::vector<char>& split) {
    const double ts = now();
    const octree::LinearTree<3> before = rf.tree;
    std::vector<char> fresh;
    fresh.reserve(rf.tree.size());
    for (std::size_t i = 0; i < rf.tree.size(); ++i) {
      if (split[i] && rf.tree.levels[i] > 0)
        for (int c = 0; c < 8; ++c) fresh.push_back(1);
      else
        fresh.push_back(0);
    }
    rf.tree = octree::split_leaves(rf.tree, split);
    rf.stats.balance_splits += static_cast<std::int64_t>(octree::balance_after_split(rf.tree, fresh));
    active = active_from(rf.tree, fresh);
    voxels_ok = carry_voxel_flags(before, voxels_ok, rf.tree);
    ls = carry_labels(before, ls, rf.tree, pyramid);
    t_split += now() - ts;
  };
  for (rf.stats.rounds = 1; rf.stats.rounds <= opt.max_rounds; ++rf.stats.rounds) {
    if (opt.progress) opt.progress("octree", std::min(0.95, rf.stats.rounds / 40.0));
    double t = now();
    std::vector<char> split(rf.tree.size(), 0);
    SplitReasons r;
    analyse_leaves(rf.tree, rf.rooted, pyramid, ls, active, split, r, &voxels_ok);
    t_analysis += now() - t;
    auto& acc = rf.stats.reasons;
    acc.materials += r.materials, acc.manifold += r.manifold, acc.interface_disk += r.interface_disk;
    acc.edges += r.edges, acc.faces += r.faces, acc.cycle += r.cycle;
    std::size_t n = 0;
    for (char c : split) n += c != 0;
    if (std::getenv("HORD_DEBUG") || std::getenv("HORD_PROFILE"))
      fmt::print(stderr, "round {}: {} leaves, {} active, analysis {:.2f}s, topology splits {} (manifold {} local {} faces {} cycle {})\n",
                 rf.stats.rounds, rf.tree.size(), active.size(), now() - t, n, r.manifold, r.interface_disk, r.faces, r.cycle);
    if (n) {
      rf.stats.topology_splits += static_cast<std::int64_t>(n);
      split_and_balance(split);
      continue;
    }
    // Every leaf's own conditions hold (this round checked every leaf whose
    // neighbourhood changed since it last passed): the full analysis of the
    // minimal edges and faces builds the surface, and must agree. HORD_DEBUG
    // also repeats the leaf conditions on the whole tree.
    t = now();
    // After the first, the last full analysis is updated where the tree changed
    // (HORD_DEBUG: analysed in full, with every leaf's conditions again).
    if (analysed_tree.size() && !edges_released && !std::getenv("HORD_DEBUG"))
      rf.analysis = update_analysis(analysed_tree, std::move(rf.analysis), rf.tree, rf.rooted, pyramid);
    else
      rf.analysis = analyse(rf.tree, rf.rooted, pyramid, std::getenv("HORD_DEBUG") != nullptr);
    analysed_tree = rf.tree;
    edges_released = false;
    t_analysis += now() - t;
    if (std::getenv("HORD_PROFILE")) fmt::print(stderr, "round {}: full analysis {:.2f}s\n", rf.stats.rounds, now() - t);
    debug_memory("full analysis");
    if (rf.analysis.splits()) {
      rf.stats.topology_splits += static_cast<std::int64_t>(rf.analysis.splits());
      split_and_balance(rf.analysis.split);
      continue;
    }
    // The surface reads the analysis's faces, not its edges. After a
    // fidelity round that split few leaves this round is likely the last:
    // the edges (about 40 % of the analysis) are freed before the surface is
    // built, which was the refinement's peak (aal: 569 -> 515 MB). Should
    // fidelity split after all, the next round analyses in full instead of
    // updating (the same analysis: tested).
    if (last_fidelity_splits >= 0 &&
        static_cast<double>(last_fidelity_splits) < opt.release_edges_below * static_cast<double>(rf.tree.size())) {
      release_edges(rf.analysis);
      edges_released = true;
    }
    t = now();
    rf.surface = {};  // the last round's, if any, freed before the new one is built (nothing reads it)
    rf.surface = build_surface(rf.tree, rf.analysis);
    t_surface += now() - t;
    debug_memory("surface");
    t = now();
    std::fill(split.begin(), split.end(), 0);
    const FidelityVerdict fv = fidelity_splits(rf, ref, opt, split, opt.incremental_fidelity ? &fidelity_memo : nullptr);
    t_fidelity += now() - t;
    debug_memory("fidelity");
    std::size_t m = 0;
    for (char c : split) m += c != 0;
    if (fv.violations > 0 && m == 0) throw Failure(unreachable_bound_message(grid, opt.h_im, opt.h_mi, opt.world_unit));
    last_fidelity_splits = static_cast<std::int64_t>(m);
    if (std::getenv("HORD_DEBUG") || std::getenv("HORD_PROFILE"))
      fmt::print(stderr, "round {}: fidelity splits {} ({:.2f}s; checked {} facets, {} pieces)\n", rf.stats.rounds, m, now() - t,
                 fidelity_memo.facets_checked, fidelity_memo.pieces_checked);
    if (!m) {
      // Every local condition and both bounds hold. Verify the topology of the
      // whole filled mesh against the image; where it differs, refine around
      // the points where the boundary complexes differ (worst case: down to
      // voxels, which are exact).
      // Freed before the peak, the whole fill with its adjacency (a later
      // round checks fidelity in full, and analyses in full).
      if (!opt.verify_topology) break;
      fidelity_memo = {};
      release_edges(rf.analysis);
      analysed_tree = {};
      t = now();
      const std::size_t culprits = topology_splits(rf, image_topo, split, &rf.fill);
      t_verify += now() - t;
      debug_memory("topology verification");
      if (std::getenv("HORD_DEBUG")) fmt::print(stderr, "round {}: topology verification splits {}\n", rf.stats.rounds, culprits);
      if (!culprits) break;
      rf.stats.verification_splits += static_cast<std::int64_t>(culprits);
      split_and_balance(split);
      continue;
    }
    rf.stats.fidelity_splits += static_cast<std::int64_t>(m);
    rf.surface = {};  // rebuilt after the splits; freed before the next analysis, which was the peak
    split_and_balance(split);
  }
  if (rf.stats.rounds > opt.max_rounds) throw Failure("octree refinement did not converge");
  rf.stats.seconds.emplace_back("analysis", t_analysis);
  rf.stats.seconds.emplace_back("surface", t_surface);
  rf.stats.seconds.emplace_back("fidelity", t_fidelity);
  rf.stats.seconds.emplace_back("verify", t_verify);
  rf.stats.seconds.emplace_back("split", t_split);
  (void)t0;
  return rf;
}

}  // namespace hord::surface
