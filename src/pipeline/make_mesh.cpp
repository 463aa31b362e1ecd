#include <fmt/format.h>

#include <chrono>
#include <cmath>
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
#include "surface/size_splits.hpp"
#include "surface/tree_summary.hpp"
#include "util/peak_memory.hpp"

namespace hord {

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// The steps that differ between dimensions; the pipeline below is one.
surface::Refined refine_tree(const IsoGrid<3>& g, const surface::RefineOptions& o) { return surface::refine(g, o); }
surface::Refined2 refine_tree(const IsoGrid<2>& g, const surface::RefineOptions& o) { return surface::refine_2d(g, o); }
std::size_t surface_size(const surface::Refined& rf) { return rf.surface.tris.size(); }
std::size_t surface_size(const surface::Refined2& rf) { return rf.surface.segments.size(); }
fill::LatticeTets fill_tree(surface::Refined& rf, const MeshOptions& o) {
  // Refinement's last topology verification filled the final tree already.
  if (!o.keep_background && !rf.fill.tets.empty()) return std::move(rf.fill);
  // The fill reads the tree and the analysis's leaves and faces only.
  rf.surface = {};
  surface::release_edges(rf.analysis);
  return fill::fill_octree(rf.tree, rf.analysis, o.background, o.keep_background, rf.fill_max_edge);
}
fill::LatticeTris fill_tree(surface::Refined2& rf, const MeshOptions& o) {
  return fill::fill_quadtree(rf.tree, rf.analysis, o.background, o.keep_background);
}
auto& cells_of(fill::LatticeTets& m) { return m.tets; }
auto& cells_of(fill::LatticeTris& m) { return m.tris; }
decimate::Stats decimate_mesh(fill::LatticeTets& m, const IsoGrid<3>& iso, const surface::Refined& rf,
                              const decimate::Options& o) {
  const decimate::Input in{&iso, &rf.rooted, &rf.tree, &rf.reference};
  return decimate::decimate(m, in, o);
}
decimate::Stats decimate_mesh(fill::LatticeTris& m, const IsoGrid<2>& iso, const surface::Refined2& rf,
                              const decimate::Options& o) {
  const decimate::Input2 in{&iso, &rf.rooted, &rf.reference};
  return decimate::decimate_2d(m, in, o);
}
// A mirrored frame turns positive lattice orientation negative in the world.
void reorient(std::array<std::int32_t, 4>& c) { std::swap(c[2], c[3]); }
void reorient(std::array<std::int32_t, 3>& c) { std::swap(c[1], c[2]); }
template <int D>
bool mirrored(const Frame<D>& f) {
  const auto& M = f.direction;
  if constexpr (D == 2)
    return M[0] * M[3] - M[1] * M[2] < 0;
  else
    return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]) < 0;
}

// Records a stage's time and the process's peak memory so far (the peak is
// monotone: the first stage whose value jumps is the one that needed it).
template <int D>
void stage_done(MeshResultOf<D>& out, const char* stage, double started) {
  out.seconds.emplace_back(stage, now() - started);
  out.peak_rss_kb_after.emplace_back(stage, peak_rss_kb());
}

// One meshing; verify_in_refinement: refinement verifies the fill's topology.
template <int D>
Result<MeshResultOf<D>> mesh_once(const LabelImage<D>& image, const MeshOptions& opt, bool verify_in_refinement) {
  return catch_failure("mesh", [&]() -> Result<MeshResultOf<D>> {
    const double bound = D == 3 ? kFillDihedralBound : kFillAngleBound2D;
    if (opt.h_im < 0 || opt.h_mi < 0) return Error{"mesh: Hausdorff bounds must be >= 0"};
    if (opt.angle > bound + 1e-9)
      return Error{fmt::format("mesh: --angle {:g} is above the guaranteed bound {:.2f}° of the {}D fill stencils", opt.angle,
                               bound, D)};
    MeshResultOf<D> out;
    double t = now();
    const IsoGrid<D> iso = make_iso_grid(image);
    surface::RefineOptions ro = surface::refine_options(opt, iso);
    ro.verify_topology = verify_in_refinement;
    // The element-size bound in iso voxels: leaves at most that big, and no
    // collapse that makes a longer edge.
    std::optional<double> max_edge_u;
    if (opt.max_edge) {
      const double unit = opt.mm ? iso.cell : 1.0;
      if (!std::isfinite(*opt.max_edge) || *opt.max_edge <= 0)
        return Error{fmt::format("mesh: --max-edge must be a positive length, not {:g}", *opt.max_edge)};
      max_edge_u = *opt.max_edge / unit;
      ro.max_leaf_level = surface::max_leaf_level(*max_edge_u);
      ro.max_edge = *max_edge_u;
      if (ro.max_leaf_level < 0)
        return Error{opt.mm ? fmt::format("mesh: --max-edge {:g} (world units) is shorter than one voxel ({:g}), the edge of "
                                          "the smallest octree leaf: use --max-edge {:g} or more",
                                          *opt.max_edge, unit, unit)
                            : fmt::format("mesh: --max-edge {:g} voxels is shorter than one voxel, the edge of the smallest "
                                          "octree leaf: use --max-edge 1 or more",
                                          *opt.max_edge)};
      ro.bound_background = opt.keep_background;
    }
    auto rf = refine_tree(iso, ro);
    out.octree = surface::summarise_tree(rf);
    out.seconds_refine = rf.stats.seconds;
    out.surface_facets = static_cast<std::int64_t>(surface_size(rf));
    stage_done(out, "refine", t);
    t = now();
    if (opt.progress) opt.progress("fill", 0.0);
    auto lt = fill_tree(rf, opt);
    out.filled_cells = static_cast<std::int64_t>(cells_of(lt).size());
    out.filled_points = static_cast<std::int64_t>(lt.points.size());
    stage_done(out, "fill", t);
    // Only the tree is needed from here on.
    rf.analysis = {};
    rf.surface = {};
    if (opt.decimate) {
      t = now();
      if (opt.progress) opt.progress("decimate", 0.0);
      decimate::Options dop;
      dop.angle = opt.angle;
      dop.h_im = ro.h_im;
      dop.h_mi = ro.h_mi;
      dop.background = opt.background;
      dop.block_voxels = opt.decimate_block;
      dop.max_edge = max_edge_u;
      if (opt.progress) dop.progress = [&](double f) { opt.progress("decimate", f); };
      const decimate::Stats ds = decimate_mesh(lt, iso, rf, dop);
      out.decimation = {ds.attempts, ds.accepted, ds.rejected_stratum, ds.rejected_link, ds.rejected_quality,
                        ds.rejected_mesh_to_image, ds.rejected_image_to_mesh, ds.rejected_manifold, ds.rejected_embedding, ds.passes,
                        ds.deferred, ds.rejected_edge_length, ds.repeats_skipped};
      out.decimation_cost = {ds.seconds, ds.seconds_by_outcome, ds.seconds_by_step, ds.bytes};
      stage_done(out, "decimate", t);
    }
    t = now();
    Mesh<D>& m = out.mesh;
    m.frame = image.frame;
    m.points.resize(lt.points.size());
    for (std::size_t i = 0; i < lt.points.size(); ++i) m.points[i] = iso.u_to_world(rf.rooted.to_u(lt.points[i]));
    m.cells = cells_of(lt);
    m.labels.assign(lt.labels.begin(), lt.labels.end());
    if (mirrored(image.frame))
      for (auto& c : m.cells) reorient(c);
    std::map<std::int32_t, std::int64_t> per;
    for (auto l : m.labels) ++per[l];
    out.cells_per_material.assign(per.begin(), per.end());
    stage_done(out, "output", t);
    if (opt.verify) {
      t = now();
      if (opt.progress) opt.progress("verify", 0.0);
      CheckOptions co;
      co.angle = opt.angle;
      co.h_im = opt.h_im;
      co.h_mi = opt.h_mi;
      co.mm = opt.mm;
      co.background = opt.background;
      co.max_edge = opt.max_edge;
      // The refinement computed the image's invariants on its native voxels,
      // as the check would (the mesh's are computed afresh).
      co.image_topology = rf.image_topology;
      // And the native voxel faces it certified fidelity against (the same
      // image, background and reference the check would build).
      if (rf.reference.native) {
        if constexpr (D == 2) co.reference_2d = &rf.reference;
        else co.reference_3d = &rf.reference;
      }
      out.verification = check_mesh(image, m, co);
      stage_done(out, "verify", t);
    }
    out.peak_rss_kb = peak_rss_kb();
    return out;
  });
}

template <int D>
Result<MeshResultOf<D>> mesh_image(const LabelImage<D>& image, const MeshOptions& opt) {
  const bool deferred = opt.verify && opt.topology_verification == MeshOptions::TopologyVerification::deferred;
  auto r = mesh_once(image, opt, !deferred);
  if (!deferred || !r) return r;
  const bool mismatch = opt.simulate_topology_mismatch || !r->verification->topology_mismatches.empty();
  if (!mismatch) return r;
  // The fill's topology differed from the image's (the decimation keeps it):
  // mesh again, refining where the whole fill differs, as without verify.
  r = Error{""};
  r = mesh_once(image, opt, true);
  if (r) r->reverified = true;
  return r;
}

}  // namespace

Result<MeshResult> make_mesh(const Image3& image, const MeshOptions& opt) { return mesh_image(image, opt); }
Result<MeshResult2> make_mesh(const Image2& image, const MeshOptions& opt) { return mesh_image(image, opt); }

template <int D>
nlohmann::json to_json(const MeshResultOf<D>& r, const MeshOptions& o) {
  const char* cells = D == 3 ? "tetrahedra" : "triangles";
  nlohmann::json j;
  j["options"] = {{"angle", o.angle}, {"h_im", o.h_im}, {"h_mi", o.h_mi}, {"mm", o.mm}, {"decimate", o.decimate},
                  {"background", o.background}};
  if (o.max_edge) j["options"]["max_edge"] = *o.max_edge;
  const auto& s = r.octree;
  j["octree"] = {{"leaves", s.leaves}, {"rounds", s.rounds}, {"root_level", s.root_level},
                 {"leaves_per_level", s.leaves_per_level}, {"two_material_leaves", s.two_material_leaves},
                 {"size_splits", s.split_size}};
  j["dimension"] = D;
  j[D == 3 ? "surface_triangles" : "surface_segments"] = r.surface_facets;
  if (o.decimate) {
    const auto& d = r.decimation;
    j["decimation"] = {{"passes", d.passes}, {"attempts", d.attempts}, {"accepted", d.accepted}, {"deferred", d.deferred},
                       {"repeats_skipped", d.repeats_skipped},
                       {"rejected", {{"stratum", d.rejected_stratum}, {"link", d.rejected_link}, {"quality", d.rejected_quality},
                                     {"mesh_to_image", d.rejected_mesh_to_image}, {"image_to_mesh", d.rejected_image_to_mesh},
                                     {"single_manifold", d.rejected_manifold}, {"embedding", d.rejected_embedding},
                                     {"edge_length", d.rejected_edge_length}}}};
  }
  j["filled"] = {{cells, r.filled_cells}, {"points", r.filled_points}};
  j["topology_verification"] = {
      {"where", o.verify && o.topology_verification == MeshOptions::TopologyVerification::deferred ? "final check" : "refinement"},
      {"meshed_again", r.reverified}};
  j["output"] = {{cells, r.mesh.cells.size()}, {"points", r.mesh.points.size()}};
  nlohmann::json per = nlohmann::json::object();
  for (const auto& [l, n] : r.cells_per_material) per[std::to_string(l)] = n;
  j[std::string(cells) + "_per_material"] = per;
  for (const auto& [st, t] : r.seconds) j["seconds"][st] = t;
  for (const auto& [st, t] : r.seconds_refine) j["seconds_refine"][st] = t;
  if (o.decimate) {
    const auto& c = r.decimation_cost;
    for (const auto& [st, t] : c.seconds) j["seconds_decimate"][st] = t;
    for (const auto& [st, t] : c.by_outcome) j["seconds_decimate"]["by_outcome"][st] = t;
    for (const auto& [st, t] : c.by_step) j["seconds_decimate"]["by_step"][st] = t;  // every attempt that reached the step
    j["decimation"]["bytes"] = c.bytes;
  }
  j["peak_rss_kb"] = r.peak_rss_kb;
  for (const auto& [st, kb] : r.peak_rss_kb_after) j["peak_rss_kb_after"][st] = kb;
  if (r.verification) j["verification"] = to_json(*r.verification);
  return j;
}

template nlohmann::json to_json(const MeshResultOf<2>&, const MeshOptions&);
template nlohmann::json to_json(const MeshResultOf<3>&, const MeshOptions&);

}  // namespace hord
