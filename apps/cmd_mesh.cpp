// `hord mesh INPUT -o OUTPUT`: refine, fill, decimate; summary and JSON report.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <tbb/global_control.h>

#include <chrono>
#include <iostream>

#include "cli.hpp"
#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"
#include "hord/mesher.hpp"
#include "hord/progress.hpp"
#include "hord/select_labels.hpp"
#include "hord/slice.hpp"
#include "io_helpers.hpp"
#include "pipeline/memory_estimate.hpp"
#include "util/peak_memory.hpp"

namespace hord::cli {
namespace {
struct MeshArgs {
  std::string input, output, report, slice, labels, nifti_frame;
  bool three_d = false;
  double angle = 15.0;
  std::optional<double> hausdorff, h_im, h_mi, max_edge;
  bool mm = false, no_decimate = false, quiet = false, keep_background = false, no_verify = false, msh_binary = false;
  bool no_facets = false;
  std::optional<double> max_memory_gb;  // refuse above this estimated peak
  bool no_memory_check = false;
  int threads = 0;
  int background = 0;
  int msh_version = 41;
};

// The "facet_tags" key of the report: the tag numbering (mesh_io.hpp) with
// each tag's name, material pair and facet count, as written to `output`.
template <int D>
nlohmann::json facet_tags_json(const Mesh<D>& mesh, const MeshWriteOptions& wo, const std::string& output) {
  nlohmann::json j;
  auto format = mesh_format_from_path(output);
  const bool carried = format && (*format == MeshFormat::Vtu || *format == MeshFormat::Msh ||
                                  *format == MeshFormat::Medit || *format == MeshFormat::Xdmf);
  j["written"] = wo.write_facets && carried;
  if (!j["written"]) return j;
  const FacetTags<D> ft = facet_tags(mesh, wo.outside_label);
  j["background"] = wo.outside_label;
  j["dimension"] = D - 1;
  j["numbering"] = "tag t = 1, 2, ... numbers the material pairs (a, b), a <= b, that occur, sorted ascending; "
                   "the outside counts as the background label";
  j["total_facets"] = ft.facets.size();
  switch (*format) {
    case MeshFormat::Msh: j["carried_as"] = fmt::format("physical groups of dimension {} (tag = physical tag)", D - 1); break;
    case MeshFormat::Medit: j["carried_as"] = fmt::format("{} with reference = tag", D == 3 ? "Triangles" : "Edges"); break;
    case MeshFormat::Vtu: j["carried_as"] = fmt::format("{} (cell arrays facet_tag, material_a, material_b)", facets_vtu_path(output)); break;
    default: j["carried_as"] = fmt::format("grid facet_tags (MeshTags; data in {})", xdmf_h5_path(output)); break;
  }
  j["tags"] = nlohmann::json::array();
  for (std::size_t t = 0; t < ft.pairs.size(); ++t)
    j["tags"].push_back({{"tag", t + 1},
                         {"name", facet_tag_name(ft.pairs[t], ft.background)},
                         {"materials", {ft.pairs[t][0], ft.pairs[t][1]}},
                         {"facets", ft.begin[t + 1] - ft.begin[t]}});
  return j;
}
// What was done to the input before meshing, for the report.
struct Prepared {
  std::vector<LabelSpan> keep;  // --labels (empty: all)
  std::string frame_source;     // NIfTI: which header transform the frame is
};

template <int D>
int mesh_and_write(const LabelImage<D>& im, const MeshArgs& a, const Prepared& prep, std::chrono::steady_clock::time_point t0);

template <int D>
int select_and_mesh(const LabelImage<D>& im, const MeshArgs& a, const Prepared& prep, std::chrono::steady_clock::time_point t0) {
  if (prep.keep.empty()) return mesh_and_write<D>(im, a, prep, t0);
  auto sel = select_labels(im, prep.keep, static_cast<Label>(a.background));
  if (!sel) return fail(a.input + ": " + sel.error());
  return mesh_and_write<D>(*sel, a, prep, t0);
}

int run(const MeshArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<tbb::global_control> threads;
  if (a.threads > 0)
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(a.threads));
  auto fmt_ok = mesh_format_from_path(a.output);
  if (!fmt_ok) return fail(fmt_ok.error());
  Prepared prep;
  if (!a.labels.empty()) {
    auto keep = parse_label_list(a.labels);
    if (!keep) return fail(keep.error());
    prep.keep = std::move(*keep);
  }
  ImageReadOptions ro;
  if (!a.nifti_frame.empty()) {
    auto nf = parse_nifti_frame(a.nifti_frame);
    if (!nf) return fail(nf.error());
    ro.nifti_frame = *nf;
  }
  ImageReadInfo info;
  auto any = read_label_image(a.input, ro, &info);
  if (!any) return fail(any.error());
  warn_nifti_frame(info);
  prep.frame_source = info.frame_source;
  if (!a.slice.empty()) {
    auto sl = slice_from_spec(any.value(), a.slice);
    if (!sl) return fail(a.input + ": " + sl.error());
    return select_and_mesh<2>(*sl, a, prep, t0);
  }
  if (std::holds_alternative<Image2>(any.value())) return select_and_mesh<2>(std::get<Image2>(any.value()), a, prep, t0);
  const auto& im3 = std::get<Image3>(any.value());
  if (!a.three_d) {
    auto one = as_one_slice(im3, "meshing");
    if (!one.note.empty()) std::cerr << "hord: " << a.input << ": " << one.note << "\n";
    if (one.image) return select_and_mesh<2>(*one.image, a, prep, t0);
  }
  return select_and_mesh<3>(im3, a, prep, t0);
}

template <int D>
int mesh_and_write(const LabelImage<D>& im, const MeshArgs& a, const Prepared& prep, std::chrono::steady_clock::time_point t0) {
  const char* cells = D == 3 ? "tetrahedra" : "triangles";
  MeshOptions o;
  o.angle = a.angle;
  o.h_im = a.hausdorff ? *a.hausdorff : a.h_im.value_or(1.0);
  o.h_mi = a.hausdorff ? *a.hausdorff : a.h_mi.value_or(1.0);
  o.mm = a.mm;
  o.decimate = !a.no_decimate;
  o.background = static_cast<Label>(a.background);
  o.keep_background = a.keep_background;
  o.verify = !a.no_verify;
  o.max_edge = a.max_edge;
  // Refuse before refinement when the estimated peak does not fit.
  const MemoryEstimate memory = estimate_mesh_memory(im, o);
  if (!a.no_memory_check) {
    const auto max_bytes = static_cast<std::int64_t>(a.max_memory_gb.value_or(0.0) * 1e9);
    if (auto why = memory_refusal(memory, available_memory_bytes(), current_rss_kb() * 1024, max_bytes))
      return fail(a.input + ": " + *why);
  }
  Progress progress(!a.quiet);
  o.progress = [&](const std::string& s, double f) { progress.update(s, f); };
  auto r = make_mesh(im, o);
  progress.finish();
  if (!r) return fail(a.input + ": " + r.error());
  MeshWriteOptions wo;
  wo.msh_version = a.msh_version;
  wo.msh_binary = a.msh_binary;
  wo.outside_label = a.background;
  wo.write_facets = !a.no_facets;
  const auto tw = std::chrono::steady_clock::now();
  auto w = write_mesh(r->mesh, a.output, wo);
  if (!w) return fail(w.error());
  r->seconds.emplace_back("write", std::chrono::duration<double>(std::chrono::steady_clock::now() - tw).count());
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const auto& s = r->octree;
  std::cout << fmt::format("{}: {} leaves ({} with two materials), {} rounds\n", D == 3 ? "octree" : "quadtree", s.leaves,
                           s.two_material_leaves, s.rounds)
            << fmt::format("leaves per level: {}\n", fmt::join(s.leaves_per_level, " "));
  std::cout << fmt::format("surface: {} {}\n", r->surface_facets, D == 3 ? "triangles" : "segments");
  std::cout << fmt::format("filled: {} {}, {} points\n", r->filled_cells, cells, r->filled_points);
  if (o.decimate) {
    const auto& d = r->decimation;
    std::cout << fmt::format("decimation: {} of {} collapses accepted in {} passes (rejected: stratum {}, link {}, quality {}, "
                             "h(M,I) {}, h(I,M) {}, single manifold {}, embedding {}{})\n",
                             d.accepted, d.attempts, d.passes, d.rejected_stratum, d.rejected_link, d.rejected_quality,
                             d.rejected_mesh_to_image, d.rejected_image_to_mesh, d.rejected_manifold, d.rejected_embedding,
                             o.max_edge ? fmt::format(", edge length {}", d.rejected_edge_length) : std::string());
  }
  std::cout << fmt::format("output: {} {}, {} points -> {}\n", r->mesh.cells.size(), cells, r->mesh.points.size(), a.output);
  const nlohmann::json facets = facet_tags_json(r->mesh, wo, a.output);
  if (facets["written"])
    std::cout << fmt::format("facet tags: {} {} in {} tags ({})\n", facets["total_facets"].get<std::size_t>(),
                             D == 3 ? "triangles" : "segments", facets["tags"].size(),
                             facets["carried_as"].get<std::string>());
  std::cout << cells << " per material:";
  int shown = 0;
  for (const auto& [l, n] : r->cells_per_material) {
    if (shown++ == 12) {
      std::cout << " ...";
      break;
    }
    std::cout << fmt::format(" {}:{}", l, n);
  }
  std::cout << "\n";
  if (r->verification) {
    const auto& v = *r->verification;
    std::cout << fmt::format("quality: {} min {:.3f}°, max {:.3f}° (bound {:g}°)\n", D == 3 ? "dihedral" : "angle", v.quality.min_angle,
                             v.quality.max_angle, o.angle);
    std::cout << fmt::format("fidelity: h(M,I) <= {:.4f}, h(I,M) <= {:.4f} voxels (bounds {:g}, {:g}{})\n",
                             v.fidelity.worst_mesh_to_image.hi, v.fidelity.worst_image_to_mesh.hi, o.h_mi, o.h_im,
                             o.mm ? " mm" : "");
    if (o.max_edge)
      std::cout << fmt::format("edges: longest {:.4f} voxels, {:.4g} world units (bound {:g}{})\n", v.edges.max_voxels,
                               v.edges.max_world, *o.max_edge, o.mm ? " world units" : " voxels");
    std::cout << fmt::format("validity: {}; topology: {}\n", v.validity.valid() ? "valid" : "INVALID",
                             v.topology_mismatches.empty() ? "all invariants match the image" : fmt::format("{} mismatches", v.topology_mismatches.size()));
  }
  std::cout << "time:";
  for (const auto& [st, t] : r->seconds) std::cout << fmt::format(" {} {:.2f}s", st, t);
  std::cout << fmt::format(" (total {:.2f}s, peak memory {:.0f} MB)\n", total, static_cast<double>(r->peak_rss_kb) / 1024.0);
  std::cout << "peak memory after each stage:";
  for (const auto& [st, kb] : r->peak_rss_kb_after) std::cout << fmt::format(" {} {:.0f} MB", st, static_cast<double>(kb) / 1024.0);
  std::cout << "\n";
  std::cout << fmt::format("memory estimate: {:.0f} MB ({} voxels, {} boundary voxels, {} labels, {} threads)\n",
                           static_cast<double>(memory.bytes) / 1e6, memory.voxels, memory.boundary_voxels, memory.labels,
                           memory.threads);
  if (!a.report.empty()) {
    auto j = to_json(*r, o);
    j["memory_estimate"] = {{"bytes", memory.bytes}, {"voxels", memory.voxels},
                            {"boundary_voxels", memory.boundary_voxels}, {"labels", memory.labels},
                            {"threads", memory.threads}};
    j["seconds_total"] = total;
    j["input"] = a.input;
    j["output"]["file"] = a.output;
    j["facet_tags"] = facets;
    if (!prep.keep.empty()) j["options"]["labels"] = label_list_text(prep.keep);
    if (!prep.frame_source.empty()) j["nifti_frame"] = prep.frame_source;  // which header transform the frame is
    auto wr = write_json(a.report, j);
    if (!wr) return fail(wr.error());
  }
  if (r->verification && !r->verification->passed()) {
    std::cerr << "hord: mesh: the result does not meet every guarantee (see above); this is a bug, please report it\n";
    return kExitCheckFailed;
  }
  return kExitOk;
}

Register reg([](CLI::App& app, Context& ctx) {
  auto args = std::make_shared<MeshArgs>();
  auto* c = app.add_subcommand("mesh", "Mesh a label image with tetrahedra (3D) or triangles (2D)");
  c->add_option("INPUT", args->input, "label image")->required();
  c->add_option("-o,--output", args->output, "output mesh (.vtu .msh .mesh .inp .stl .obj .ply .xdmf)")->required();
  c->add_option("--angle", args->angle, "minimum dihedral (3D) or planar (2D) angle bound, degrees (default 15; at most 35.26 in 3D, 45 in 2D)");
  c->add_option("--slice", args->slice, "mesh one slice of a 3D image in 2D: x=K, y=K or z=K");
  c->add_flag("--3d", args->three_d, "mesh a one-voxel-thick 3D image as a 3D slab (default: in 2D, as its slice)");
  c->add_option("--labels", args->labels, "mesh only these labels, e.g. 3,7,12 or 1-40 (the others count as background)");
  c->add_option("--nifti-frame", args->nifti_frame, "NIfTI: take the frame from the qform or the sform (default: ITK's choice)")
      ->check(CLI::IsMember({"qform", "sform"}));
  auto* h = c->add_option("--hausdorff", args->hausdorff, "two-sided Hausdorff bound, both directions (default 1 voxel)");
  c->add_option("--h-im", args->h_im, "bound on h(image, mesh)")->excludes(h);
  c->add_option("--h-mi", args->h_mi, "bound on h(mesh, image)")->excludes(h);
  c->add_option("--max-edge", args->max_edge,
                 "no edge longer than this (voxels of the smallest spacing, or world units with --mm; at least 1 voxel)")
      ->check(CLI::PositiveNumber);
  c->add_flag("--mm", args->mm, "distances (and --max-edge) in world units instead of voxels");
  c->add_flag("--no-decimate", args->no_decimate, "keep the filled octree mesh");
  c->add_option("--threads", args->threads, "worker threads (0: all cores)");
  c->add_option("--background", args->background, "background label (not meshed)");
  c->add_flag("--keep-background", args->keep_background, "also mesh the background, labelled");
  c->add_option("--report", args->report, "write a JSON report");
  c->add_flag("--no-verify", args->no_verify, "skip the final hord check of the result");
  c->add_option("--msh-version", args->msh_version, "Gmsh format: 41 or 22")->check(CLI::IsMember({22, 41}));
  c->add_flag("--msh-binary", args->msh_binary, "binary Gmsh file");
  c->add_flag("--no-facets", args->no_facets, "do not write the tagged boundary facets (.msh .mesh .vtu .xdmf)");
  c->add_option("--max-memory", args->max_memory_gb,
                 "refuse (exit 2) when the estimated peak memory exceeds this many GB (always refused beyond the "
                 "memory available)")
      ->check(CLI::PositiveNumber);
  c->add_flag("--no-memory-check", args->no_memory_check, "mesh even when the memory estimate says it will not fit");
  c->add_flag("-q,--quiet", args->quiet, "no progress output");
  c->callback([args, &ctx] { ctx.result = run(*args); });
});
}  // namespace
}  // namespace hord::cli
