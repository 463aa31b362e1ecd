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
#include "check/validity.hpp"
#include "hord/error.hpp"

namespace hord::surface {

namespace {
double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

Vec<3> lattice_to_u(const RootedGrid<3>& g, const Lattice<3>& p) { return g.to_u(p); }

RootedGrid<3> place_root(const IsoGrid<3>& grid, Label background, double margin, int* root_level) {
  IVec<3> lo{}, hi{};
  lo.fill(std::numeric_limits<std::int64_t>::max());
  hi.fill(std::numeric_limits<std::int64_t>::min());
  const auto lab = detail::grid_labels(grid);
  bool any = false;
  IVec<3> j{};
  std::size_t k = 0;
  for (j[2] = 0; j[2] < grid.dims[2]; ++j[2])
    for (j[1] = 0; j[1] < grid.dims[1]; ++j[1])
      for (j[0] = 0; j[0] < grid.dims[0]; ++j[0], ++k) {
        if (lab[k] == background) continue;
        any = true;
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], j[a]), hi[a] = std::max(hi[a], j[a]);
      }
  if (!any) throw Failure("the image holds only background (label " + std::to_string(background) + ")");
  const auto m = static_cast<std::int64_t>(std::ceil(std::max(margin, 1.0)));
  std::int64_t extent = 0;
  for (int a = 0; a < 3; ++a) extent = std::max(extent, hi[a] - lo[a] + 1 + 2 * m);
  int level = 0;
  while ((std::int64_t(1) << level) < extent) ++level;
  if (level > 19) throw Failure("the image is too large for the octree (more than 2^19 voxels along an axis)");
  RootedGrid<3> r;
  r.grid = &grid;
  r.background = background;
  for (int a = 0; a < 3; ++a) {
    // Centre the object in the root.
    const std::int64_t slack = (std::int64_t(1) << level) - (hi[a] - lo[a] + 1);
    r.origin[a] = lo[a] - slack / 2;
  }
  *root_level = level;
  return r;
}

namespace {

// Marks leaves violating fidelity; returns how many triangles and image faces failed.
std::int64_t fidelity_splits(const Refined& rf, const std::vector<detail::ImageFace<3>>& faces,
                             const RefineOptions& opt, std::vector<char>& split) {
  using namespace detail::engine;
  const auto& S = rf.surface;
  std::vector<Vec<3>> u(S.points.size());
  std::vector<std::array<std::int64_t, 3>> iu(S.points.size());
  for (std::size_t i = 0; i < u.size(); ++i) {
    u[i] = lattice_to_u(rf.rooted, S.points[i]);
    for (int a = 0; a < 3; ++a) iu[i][a] = std::llround(u[i][a] * detail::kPredicateScale);
  }
  std::map<Label, std::pair<std::vector<std::int32_t>, std::vector<std::int32_t>>> per;
  for (std::size_t i = 0; i < faces.size(); ++i)
    for (Label l : {faces[i].below, faces[i].above})
      if (l != opt.background) per[l].first.push_back(static_cast<std::int32_t>(i));
  // One facet per (triangle, non-background side), remembering its triangle.
  std::vector<detail::MeshFacet<3>> facets;
  std::vector<std::int32_t> facet_tri;
  for (std::size_t t = 0; t < S.tris.size(); ++t)
    for (int s = 0; s < 2; ++s) {
      const Label l = S.sides[t][static_cast<std::size_t>(s)];
      if (l == opt.background) continue;
      per[l].second.push_back(static_cast<std::int32_t>(facets.size()));
      facets.push_back({l, S.sides[t][static_cast<std::size_t>(1 - s)], S.tris[t]});
      facet_tri.push_back(static_cast<std::int32_t>(t));
    }
  std::int64_t bad = 0;
  auto mark = [&](std::int64_t leaf) {
    if (leaf >= 0 && rf.tree.levels[static_cast<std::size_t>(leaf)] > 0) split[static_cast<std::size_t>(leaf)] = 1;
  };
  const Vec<3> one{1.0, 1.0, 1.0};
  for (const auto& [label, ids] : per) {
    FaceTargets<3> image;
    image.build(faces, ids.first, rf.grid->dims, one);
    FacetTargets<3> mesh;
    mesh.build(facets, ids.second, u, iu, 0.0);
    // h(M_L, I_L): every surface triangle of L within h_mi of L's voxel faces.
    std::vector<SimplexPiece<3>> mp(ids.second.size());
    for (std::size_t k = 0; k < mp.size(); ++k) mp[k].c = mesh.tri[k];
    const auto bad_m = violations<3>(mp, image, opt.h_mi, opt.certify_tolerance);
    for (std::size_t k = 0; k < mp.size(); ++k) {
      if (!bad_m[k]) continue;
      ++bad;
      for (auto leaf : S.owners[static_cast<std::size_t>(facet_tri[static_cast<std::size_t>(ids.second[k])])]) mark(leaf);
    }
    // h(I_L, M_L): every voxel face of L within h_im of L's surface.
    std::vector<BoxPiece<3>> ip(ids.first.size());
    for (std::size_t k = 0; k < ip.size(); ++k) ip[k] = BoxPiece<3>::from(image.rects[k]);
    const auto bad_i = violations<3>(ip, mesh, opt.h_im, opt.certify_tolerance);
    for (std::size_t k = 0; k < ip.size(); ++k) {
      if (!bad_i[k]) continue;
      ++bad;
      const auto& f = faces[static_cast<std::size_t>(ids.first[k])];
      for (int side = 0; side < 2; ++side) {
        octree::Point<3> p{};
        for (int a = 0; a < 3; ++a) p[a] = static_cast<std::int32_t>(f.p[a] - rf.rooted.origin[a]);
        if (side == 0) p[static_cast<std::size_t>(f.axis)] -= 1;
        mark(rf.tree.find_or_none(p));
      }
    }
  }
  return bad;
}

}  // namespace

Refined refine(const IsoGrid<3>& grid, const RefineOptions& opt) {
  Refined rf;
  rf.grid = &grid;
  int root_level = 0;
  double t0 = now();
  rf.rooted = place_root(grid, opt.background, std::max(opt.h_im, opt.h_mi) + 1.0, &root_level);
  octree::LabelPyramid<3> pyramid(rf.rooted, root_level);
  const auto lab = detail::grid_labels(grid);
  const auto faces = detail::image_faces(grid, lab, opt.background);
  rf.stats.seconds.emplace_back("setup", now() - t0);
  t0 = now();
  rf.tree = octree::make_root<3>(root_level);
  // Materials first: cheap, and most early splits are for it.
  while (true) {
    rf.stats.balance_splits += static_cast<std::int64_t>(octree::balance(rf.tree));
    std::vector<char> split(rf.tree.size(), 0);
    std::int64_t n = 0;
    for (std::size_t i = 0; i < rf.tree.size(); ++i)
      if (rf.tree.levels[i] > 0 && pyramid.query(rf.tree.anchor(i), rf.tree.levels[i]).n >= 3) split[i] = 1, ++n;
    if (!n) break;
    rf.stats.material_splits += n;
    rf.tree = octree::split_leaves(rf.tree, split);
  }
  double t_analysis = 0, t_surface = 0, t_fidelity = 0;
  for (rf.stats.rounds = 1; rf.stats.rounds <= opt.max_rounds; ++rf.stats.rounds) {
    if (opt.progress) opt.progress("octree", std::min(0.95, rf.stats.rounds / 40.0));
    double t = now();
    rf.stats.balance_splits += static_cast<std::int64_t>(octree::balance(rf.tree));
    rf.analysis = analyse(rf.tree, rf.rooted, pyramid);
    t_analysis += now() - t;
    const auto& r = rf.analysis.reasons;
    auto& acc = rf.stats.reasons;
    acc.materials += r.materials, acc.manifold += r.manifold, acc.interface_disk += r.interface_disk;
    acc.edges += r.edges, acc.faces += r.faces, acc.cycle += r.cycle;
    const std::size_t n = rf.analysis.splits();
    if (std::getenv("HORD_DEBUG"))
      fmt::print(stderr, "round {}: {} leaves, analysis {:.2f}s, topology splits {} (manifold {} local {} faces {} cycle {})\n",
                 rf.stats.rounds, rf.tree.size(), now() - t, n, r.manifold, r.interface_disk, r.faces, r.cycle);
    if (n) {
      rf.stats.topology_splits += static_cast<std::int64_t>(n);
      rf.tree = octree::split_leaves(rf.tree, rf.analysis.split);
      continue;
    }
    t = now();
    rf.surface = build_surface(rf.tree, rf.analysis);
    t_surface += now() - t;
    t = now();
    std::vector<char> split(rf.tree.size(), 0);
    fidelity_splits(rf, faces, opt, split);
    t_fidelity += now() - t;
    std::size_t m = 0;
    for (char c : split) m += c != 0;
    if (std::getenv("HORD_DEBUG")) fmt::print(stderr, "round {}: fidelity splits {} ({:.2f}s)\n", rf.stats.rounds, m, now() - t);
    if (!m) break;
    rf.stats.fidelity_splits += static_cast<std::int64_t>(m);
    rf.tree = octree::split_leaves(rf.tree, split);
  }
  if (rf.stats.rounds > opt.max_rounds) throw Failure("octree refinement did not converge");
  rf.stats.seconds.emplace_back("materials", 0.0);
  rf.stats.seconds.emplace_back("analysis", t_analysis);
  rf.stats.seconds.emplace_back("surface", t_surface);
  rf.stats.seconds.emplace_back("fidelity", t_fidelity);
  (void)t0;
  return rf;
}

}  // namespace hord::surface
