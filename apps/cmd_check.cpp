// `hord check IMAGE MESH`: validity, quality, fidelity and topology of a mesh.
#include <fmt/format.h>

#include <iostream>

#include "cli.hpp"
#include "hord/check.hpp"
#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"
#include "hord/progress.hpp"
#include "hord/select_labels.hpp"
#include "hord/slice.hpp"
#include "io_helpers.hpp"

namespace hord::cli {
namespace {
struct Args {
  std::string image, mesh, json, plot, label_array, slice, labels, nifti_frame;
  bool three_d = false;
  std::optional<double> angle, hausdorff, h_im, h_mi, max_edge;
  double tolerance = 0.01;
  bool mm = false, native = false, resampled = false, quiet = false, no_topology = false, no_fidelity = false;
  int background = 0;
};

template <int D>
int run(const LabelImage<D>& full_image, const Mesh<D>& full_mesh, const Args& a) {
  // --labels: the other labels are outside, in the image and in the mesh.
  std::optional<LabelImage<D>> selected_image;
  std::optional<Mesh<D>> selected_mesh;
  if (!a.labels.empty()) {
    auto keep = parse_label_list(a.labels);
    if (!keep) return fail(keep.error());
    auto sel = select_labels(full_image, *keep, static_cast<Label>(a.background));
    if (!sel) return fail(a.image + ": " + sel.error());
    selected_image = std::move(*sel);
    selected_mesh = select_cells(full_mesh, *keep);
  }
  const LabelImage<D>& image = selected_image ? *selected_image : full_image;
  const Mesh<D>& mesh = selected_mesh ? *selected_mesh : full_mesh;
  CheckOptions o;
  o.angle = a.angle;
  o.h_im = a.hausdorff ? a.hausdorff : a.h_im;
  o.h_mi = a.hausdorff ? a.hausdorff : a.h_mi;
  o.mm = a.mm;
  o.max_edge = a.max_edge;
  o.background = a.background;
  o.tolerance = a.tolerance;
  o.native = !a.resampled;  // --native is the default, kept for old scripts
  o.topology = !a.no_topology;
  o.fidelity = !a.no_fidelity;
  Progress progress(!a.quiet);
  o.progress = [&](const std::string& s, double f) { progress.update(s, f); };
  auto rep = catch_failure(a.mesh, [&] { return check_mesh(image, mesh, o); });
  progress.finish();
  if (!rep) return fail(rep.error());
  std::cout << to_text(*rep);
  if (!a.json.empty()) {
    auto w = write_json(a.json, to_json(*rep));
    if (!w) return fail(w.error());
  }
  if (!a.plot.empty()) {
    auto w = write_text(a.plot, histogram_svg(rep->quality));
    if (!w) return fail(w.error());
  }
  return rep->passed() ? kExitOk : kExitCheckFailed;
}

Register reg([](CLI::App& app, Context& ctx) {
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("check", "Measure a mesh against its label image: validity, quality, fidelity, topology");
  c->add_option("IMAGE", a->image, "label image")->required();
  c->add_option("MESH", a->mesh, "mesh (.vtu .msh .mesh)")->required();
  c->add_option("--angle", a->angle, "required minimum dihedral (3D) / planar (2D) angle, degrees");
  auto* h = c->add_option("--hausdorff", a->hausdorff, "required bound on both h(I,M) and h(M,I)");
  c->add_option("--h-im", a->h_im, "required bound on h(I,M)")->excludes(h);
  c->add_option("--h-mi", a->h_mi, "required bound on h(M,I)")->excludes(h);
  c->add_option("--max-edge", a->max_edge, "required bound on the length of every edge")->check(CLI::PositiveNumber);
  c->add_flag("--mm", a->mm, "bounds in world units (default: voxels of the smallest spacing)");
  c->add_option("--tolerance", a->tolerance, "Hausdorff bracket width, voxels")->check(CLI::Range(1e-6, 1.0));
  auto* nat = c->add_flag("--native", a->native, "measure against the native (anisotropic) voxels: the default");
  c->add_flag("--resampled", a->resampled,
              "measure against the isotropic nearest-neighbour resampling the octree is built on, not the native voxels")
      ->excludes(nat);
  c->add_option("--background", a->background, "background label");
  c->add_option("--slice", a->slice, "check a 2D mesh against one slice of a 3D image: x=K, y=K or z=K");
  c->add_flag("--3d", a->three_d, "check against a one-voxel-thick 3D image as a 3D slab (default: as its slice, when the mesh is 2D)");
  c->add_option("--labels", a->labels, "check only these labels, e.g. 3,7,12 or 1-40 (the others count as background, in the image and the mesh)");
  c->add_option("--nifti-frame", a->nifti_frame, "NIfTI: take the frame from the qform or the sform (default: ITK's choice)")
      ->check(CLI::IsMember({"qform", "sform"}));
  c->add_option("--label-array", a->label_array, "cell array holding the material labels");
  c->add_option("--json", a->json, "write the full report as JSON");
  c->add_option("--plot", a->plot, "write the angle histogram as SVG");
  c->add_flag("--no-topology", a->no_topology, "skip topological invariants");
  c->add_flag("--no-fidelity", a->no_fidelity, "skip Hausdorff distances");
  c->add_flag("-q,--quiet", a->quiet, "no progress output");
  c->footer("Exit status: 0 if every requested bound and invariant holds (or none was requested), 1 if one fails, 2 on bad input.");
  c->callback([a, &ctx] {
    ImageReadOptions iro;
    if (!a->nifti_frame.empty()) {
      auto nf = parse_nifti_frame(a->nifti_frame);
      if (!nf) {
        ctx.result = fail(nf.error());
        return;
      }
      iro.nifti_frame = *nf;
    }
    ImageReadInfo info;
    auto im = read_label_image(a->image, iro, &info);
    if (!im) {
      ctx.result = fail(im.error());
      return;
    }
    warn_nifti_frame(info);
    if (!a->slice.empty()) {
      auto sl = slice_from_spec(im.value(), a->slice);
      if (!sl) {
        ctx.result = fail(a->image + ": " + sl.error());
        return;
      }
      im = Result<AnyImage>(AnyImage(std::move(*sl)));
    }
    MeshReadOptions ro;
    ro.label_array = a->label_array;
    auto me = read_mesh(a->mesh, ro);
    if (!me) {
      ctx.result = fail(me.error());
      return;
    }
    // A one-voxel-thick image is checked as its slice when the mesh is 2D, as
    // `hord mesh` meshes it (unless --3d).
    if (a->slice.empty() && !a->three_d && std::holds_alternative<Image3>(im.value()) &&
        std::holds_alternative<Mesh<2>>(me.value())) {
      auto one = as_one_slice(std::get<Image3>(im.value()), "checking");
      if (one.image) {
        std::cerr << "hord: " << a->image << ": " << one.note << "\n";
        im = Result<AnyImage>(AnyImage(std::move(*one.image)));
      }
    }
    ctx.result = std::visit(
        [&](const auto& image, const auto& mesh) -> int {
          constexpr int DI = std::decay_t<decltype(image)>::dimension;
          constexpr int DM = std::decay_t<decltype(mesh)>::dimension;
          if constexpr (DI != DM) {
            return fail(fmt::format("{}: a {}D mesh cannot be checked against the {}D image {}", a->mesh, DM, DI, a->image));
          } else {
            return run(image, mesh, *a);
          }
        },
        im.value(), me.value());
  });
});
}  // namespace
}  // namespace hord::cli
