#include <fmt/format.h>

#include <chrono>
#include <map>

#include "check/boundary_elements.hpp"
#include "decimate/decimate.hpp"
#include "decimate/decimate_2d.hpp"
#include "fill/fill_2d.hpp"
#include "surface/refine_2d.hpp"
#include "fill/fill.hpp"
#include "hord/iso_grid.hpp"
#include "hord/mesher.hpp"
#include "surface/refine.hpp"
#include "util/peak_memory.hpp"

namespace hord {

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
}  // namespace

OctreeSummary summarise_octree(const surface::Refined& rf);  // make_surface.cpp

Result<MeshResult> make_mesh(const Image3& image, const MeshOptions& opt) {
  return catch_failure("mesh", [&]() -> Result<MeshResult> {
    if (opt.h_im < 0 || opt.h_mi < 0) return Error{"mesh: Hausdorff bounds must be >= 0"};
    if (opt.angle > kFillDihedralBound + 1e-9)
      return Error{fmt::format("mesh: --angle {:g} is above the guaranteed bound {:.2f}° of the fill stencils", opt.angle,
                               kFillDihedralBound)};
    MeshResult out;
    double t = now();
    const IsoGrid<3> iso = make_iso_grid(image);
    surface::RefineOptions ro;
    const double unit = opt.mm ? iso.cell : 1.0;
    ro.h_im = opt.h_im / unit;
    ro.h_mi = opt.h_mi / unit;
    ro.background = opt.background;
    ro.progress = opt.progress;
    surface::Refined rf = surface::refine(iso, ro);
    out.octree = summarise_octree(rf);
    out.surface_facets = static_cast<std::int64_t>(rf.surface.tris.size());
    out.seconds.emplace_back("refine", now() - t);
    t = now();
    if (opt.progress) opt.progress("fill", 0.0);
    fill::LatticeTets lt = fill::fill_octree(rf.tree, rf.analysis, opt.background, opt.keep_background);
    out.filled_cells = static_cast<std::int64_t>(lt.tets.size());
    out.filled_points = static_cast<std::int64_t>(lt.points.size());
    out.seconds.emplace_back("fill", now() - t);
    // Only the tree is needed from here on.
    rf.analysis = {};
    rf.surface = {};
    if (opt.decimate) {
      t = now();
      if (opt.progress) opt.progress("decimate", 0.0);
      const auto lab = detail::grid_labels(iso);
      const auto faces = detail::image_faces(iso, lab, opt.background);
      decimate::Input di{&iso, &rf.rooted, &rf.tree, &faces};
      decimate::Options dop;
      dop.angle = opt.angle;
      dop.h_im = ro.h_im;
      dop.h_mi = ro.h_mi;
      dop.background = opt.background;
      if (opt.progress) dop.progress = [&](double f) { opt.progress("decimate", f); };
      const decimate::Stats ds = decimate::decimate(lt, di, dop);
      out.decimation = {ds.attempts, ds.accepted, ds.rejected_stratum, ds.rejected_link, ds.rejected_quality,
                        ds.rejected_mesh_to_image, ds.rejected_image_to_mesh, ds.rejected_manifold, ds.rejected_embedding, ds.passes};
      out.seconds.emplace_back("decimate", now() - t);
    }
    t = now();
    Mesh<3>& m = out.mesh;
    m.frame = image.frame;
    m.points.resize(lt.points.size());
    for (std::size_t i = 0; i < lt.points.size(); ++i) m.points[i] = iso.u_to_world(rf.rooted.to_u(lt.points[i]));
    m.cells = lt.tets;
    m.labels.assign(lt.labels.begin(), lt.labels.end());
    // A mirrored frame turns positive lattice orientation into negative world orientation.
    const auto& D = image.frame.direction;
    const double det = D[0] * (D[4] * D[8] - D[5] * D[7]) - D[1] * (D[3] * D[8] - D[5] * D[6]) + D[2] * (D[3] * D[7] - D[4] * D[6]);
    if (det < 0)
      for (auto& c : m.cells) std::swap(c[2], c[3]);
    std::map<std::int32_t, std::int64_t> per;
    for (auto l : m.labels) ++per[l];
    out.cells_per_material.assign(per.begin(), per.end());
    out.seconds.emplace_back("output", now() - t);
    if (opt.verify) {
      t = now();
      if (opt.progress) opt.progress("verify", 0.0);
      CheckOptions co;
      co.angle = opt.angle;
      co.h_im = opt.h_im;
      co.h_mi = opt.h_mi;
      co.mm = opt.mm;
      co.background = opt.background;
      out.verification = check_mesh(image, m, co);
      out.seconds.emplace_back("verify", now() - t);
    }
    out.peak_rss_kb = peak_rss_kb();
    return out;
  });
}

namespace {
OctreeSummary summarise_quadtree(const surface::Refined2& rf) {
  OctreeSummary s;
  s.rounds = rf.stats.rounds;
  s.leaves = static_cast<std::int64_t>(rf.tree.size());
  s.leaves_per_level.assign(static_cast<std::size_t>(rf.tree.root_level) + 1, 0);
  for (auto l : rf.tree.levels) ++s.leaves_per_level[l];
  for (const auto& ls : rf.analysis.leaf_labels) s.two_material_leaves += ls.n == 2;
  const auto& r = rf.stats.reasons;
  s.split_materials = rf.stats.material_splits + r.materials;
  s.split_manifold = r.manifold;
  s.split_faces = r.faces;
  s.split_cycle = r.cycle;
  s.split_fidelity = rf.stats.fidelity_splits;
  s.split_balance = rf.stats.balance_splits;
  s.split_verification = rf.stats.verification_splits;
  s.root_level = rf.tree.root_level;
  for (int a = 0; a < 2; ++a) s.root_origin[static_cast<std::size_t>(a)] = rf.rooted.origin[a];
  return s;
}
}  // namespace

Result<MeshResult2> make_mesh(const Image2& image, const MeshOptions& opt) {
  return catch_failure("mesh", [&]() -> Result<MeshResult2> {
    if (opt.h_im < 0 || opt.h_mi < 0) return Error{"mesh: Hausdorff bounds must be >= 0"};
    if (opt.angle > kFillAngleBound2D + 1e-9)
      return Error{fmt::format("mesh: --angle {:g} is above the guaranteed bound {:.0f}° of the 2D fill stencils", opt.angle,
                               kFillAngleBound2D)};
    MeshResult2 out;
    double t = now();
    const IsoGrid<2> iso = make_iso_grid(image);
    surface::RefineOptions ro;
    const double unit = opt.mm ? iso.cell : 1.0;
    ro.h_im = opt.h_im / unit;
    ro.h_mi = opt.h_mi / unit;
    ro.background = opt.background;
    ro.progress = opt.progress;
    surface::Refined2 rf = surface::refine_2d(iso, ro);
    out.octree = summarise_quadtree(rf);
    out.surface_facets = static_cast<std::int64_t>(rf.surface.segments.size());
    out.seconds.emplace_back("refine", now() - t);
    t = now();
    if (opt.progress) opt.progress("fill", 0.0);
    fill::LatticeTris lt = fill::fill_quadtree(rf.tree, rf.analysis, opt.background, opt.keep_background);
    out.filled_cells = static_cast<std::int64_t>(lt.tris.size());
    out.filled_points = static_cast<std::int64_t>(lt.points.size());
    out.seconds.emplace_back("fill", now() - t);
    if (opt.decimate) {
      t = now();
      if (opt.progress) opt.progress("decimate", 0.0);
      const auto lab = detail::grid_labels(iso);
      const auto faces = detail::image_faces(iso, lab, opt.background);
      decimate::Input2 di{&iso, &rf.rooted, &faces};
      decimate::Options dop;
      dop.angle = opt.angle;
      dop.h_im = ro.h_im;
      dop.h_mi = ro.h_mi;
      dop.background = opt.background;
      if (opt.progress) dop.progress = [&](double f) { opt.progress("decimate", f); };
      const decimate::Stats ds = decimate::decimate_2d(lt, di, dop);
      out.decimation = {ds.attempts, ds.accepted, ds.rejected_stratum, ds.rejected_link, ds.rejected_quality,
                        ds.rejected_mesh_to_image, ds.rejected_image_to_mesh, ds.rejected_manifold, ds.rejected_embedding, ds.passes};
      out.seconds.emplace_back("decimate", now() - t);
    }
    t = now();
    Mesh<2>& m = out.mesh;
    m.frame = image.frame;
    m.points.resize(lt.points.size());
    for (std::size_t i = 0; i < lt.points.size(); ++i) m.points[i] = iso.u_to_world(rf.rooted.to_u(lt.points[i]));
    m.cells = lt.tris;
    m.labels.assign(lt.labels.begin(), lt.labels.end());
    // A mirrored frame turns counter-clockwise lattice triangles clockwise in the world.
    const auto& Dm = image.frame.direction;
    if (Dm[0] * Dm[3] - Dm[1] * Dm[2] < 0)
      for (auto& c : m.cells) std::swap(c[1], c[2]);
    std::map<std::int32_t, std::int64_t> per;
    for (auto l : m.labels) ++per[l];
    out.cells_per_material.assign(per.begin(), per.end());
    out.seconds.emplace_back("output", now() - t);
    if (opt.verify) {
      t = now();
      if (opt.progress) opt.progress("verify", 0.0);
      CheckOptions co;
      co.angle = opt.angle;
      co.h_im = opt.h_im;
      co.h_mi = opt.h_mi;
      co.mm = opt.mm;
      co.background = opt.background;
      out.verification = check_mesh(image, m, co);
      out.seconds.emplace_back("verify", now() - t);
    }
    out.peak_rss_kb = peak_rss_kb();
    return out;
  });
}

template <int D>
nlohmann::json to_json(const MeshResultOf<D>& r, const MeshOptions& o) {
  const char* cells = D == 3 ? "tetrahedra" : "triangles";
  nlohmann::json j;
  j["options"] = {{"angle", o.angle}, {"h_im", o.h_im}, {"h_mi", o.h_mi}, {"mm", o.mm}, {"decimate", o.decimate},
                  {"background", o.background}};
  const auto& s = r.octree;
  j["octree"] = {{"leaves", s.leaves}, {"rounds", s.rounds}, {"root_level", s.root_level},
                 {"leaves_per_level", s.leaves_per_level}, {"two_material_leaves", s.two_material_leaves}};
  j["dimension"] = D;
  j[D == 3 ? "surface_triangles" : "surface_segments"] = r.surface_facets;
  if (o.decimate) {
    const auto& d = r.decimation;
    j["decimation"] = {{"passes", d.passes}, {"attempts", d.attempts}, {"accepted", d.accepted},
                       {"rejected", {{"stratum", d.rejected_stratum}, {"link", d.rejected_link}, {"quality", d.rejected_quality},
                                     {"mesh_to_image", d.rejected_mesh_to_image}, {"image_to_mesh", d.rejected_image_to_mesh},
                                     {"single_manifold", d.rejected_manifold}, {"embedding", d.rejected_embedding}}}};
  }
  j["filled"] = {{cells, r.filled_cells}, {"points", r.filled_points}};
  j["output"] = {{cells, r.mesh.cells.size()}, {"points", r.mesh.points.size()}};
  nlohmann::json per = nlohmann::json::object();
  for (const auto& [l, n] : r.cells_per_material) per[std::to_string(l)] = n;
  j[std::string(cells) + "_per_material"] = per;
  for (const auto& [st, t] : r.seconds) j["seconds"][st] = t;
  j["peak_rss_kb"] = r.peak_rss_kb;
  if (r.verification) j["verification"] = to_json(*r.verification);
  return j;
}

template nlohmann::json to_json(const MeshResultOf<2>&, const MeshOptions&);
template nlohmann::json to_json(const MeshResultOf<3>&, const MeshOptions&);

}  // namespace hord
