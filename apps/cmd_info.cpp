// `hord info IMAGE`: geometry, labels with voxel counts, per-label topology.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <iostream>

#include "cli.hpp"
#include "hord/image_io.hpp"
#include "hord/iso_grid.hpp"
#include "hord/topology.hpp"
#include "io_helpers.hpp"

namespace hord::cli {
namespace {
struct Args {
  std::string input, json, nifti_frame;
  int background = 0;
  bool no_topology = false;
};

// A NIfTI file's qform and sform: both printed when both are set and they
// disagree, otherwise which one the frame comes from.
void nifti_transforms(const ImageReadInfo& info, nlohmann::json& j) {
  if (!info.nifti) return;
  const auto& t = *info.nifti;
  const auto one = [](const char* name, int code, const NiftiAffine& m) {
    return code > 0 ? fmt::format("{} (code {}, {}): {}", name, code, nifti_xform_name(code), nifti_affine_text(m))
                    : fmt::format("{}: not set", name);
  };
  j["nifti"] = {{"qform_code", t.qform_code}, {"sform_code", t.sform_code}, {"frame_source", info.frame_source}};
  if (t.qform_code > 0) j["nifti"]["qform"] = t.qform;
  if (t.sform_code > 0) j["nifti"]["sform"] = t.sform;
  if (t.both_set()) j["nifti"]["corner_distance_mm"] = t.corner_distance_mm();
  const std::string source = info.frame_source.empty() ? "neither exactly" : "the " + info.frame_source;
  if (t.disagree()) {
    std::cout << "NIfTI " << one("qform", t.qform_code, t.qform) << "\n"
              << "NIfTI " << one("sform", t.sform_code, t.sform) << "\n"
              << fmt::format("NIfTI qform and sform DISAGREE: the corner voxels lie up to {:.1f} mm apart; the frame above "
                             "is {} (FSL and nibabel use the sform; --nifti-frame qform|sform chooses)\n",
                             t.corner_distance_mm(), source);
  } else if (t.qform_code > 0 || t.sform_code > 0) {
    std::cout << fmt::format("NIfTI frame: {} (qform code {}, sform code {}{})\n", source, t.qform_code, t.sform_code,
                             t.both_set() ? ", the two agree" : "");
  } else {
    std::cout << "NIfTI frame: neither qform nor sform is set (identity direction, origin 0)\n";
  }
}

template <int D>
int info(const LabelImage<D>& im, const Args& a, const ImageReadInfo& read_info) {
  nlohmann::json j;
  const auto& f = im.frame;
  std::vector<std::int64_t> dims(im.dims.begin(), im.dims.end());
  std::vector<double> sp(f.spacing.begin(), f.spacing.end()), org(f.origin.begin(), f.origin.end()),
      dir(f.direction.begin(), f.direction.end());
  std::cout << fmt::format("image: {}\n", a.input);
  std::cout << fmt::format("dimension: {}D, {} voxels\n", D, fmt::join(dims, " x "));
  std::cout << fmt::format("spacing: {}\norigin: {}\ndirection: {}\n", fmt::join(sp, " "), fmt::join(org, " "),
                           fmt::join(dir, " "));
  const auto iso = make_iso_grid(im);
  std::vector<std::int64_t> idims(iso.dims.begin(), iso.dims.end());
  if (!iso.identity)
    std::cout << fmt::format("isotropic grid for meshing: {} cells of {:g} (nearest neighbour)\n", fmt::join(idims, " x "),
                             iso.cell);
  j["file"] = a.input;
  j["dimension"] = D;
  j["dims"] = dims;
  j["spacing"] = sp;
  j["origin"] = org;
  j["direction"] = dir;
  j["iso_dims"] = idims;
  nifti_transforms(read_info, j);
  const auto counts = count_labels(im);
  std::cout << fmt::format("labels: {} (background {})\n", counts.size(), a.background);
  nlohmann::json labels = nlohmann::json::array();
  TopologyInvariants topo;
  if (!a.no_topology) topo = image_topology(iso, static_cast<Label>(a.background));
  std::cout << fmt::format("{:>6} {:>10}  {}\n", "label", "voxels", a.no_topology ? "" : "components (χ each) | boundary components (χ each)");
  for (const auto& c : counts) {
    nlohmann::json l{{"label", c.label}, {"voxels", c.voxels}};
    std::string t;
    for (const auto& m : topo.materials)
      if (m.label == c.label) {
        t = fmt::format("{} ({}) | {} ({})", m.region.components(), fmt::join(m.region.euler, " "), m.boundary.components(),
                        fmt::join(m.boundary.euler, " "));
        l["region_euler"] = m.region.euler;
        l["boundary_euler"] = m.boundary.euler;
      }
    std::cout << fmt::format("{:>6} {:>10}  {}\n", c.label, c.voxels, t);
    labels.push_back(l);
  }
  j["labels"] = labels;
  if (!a.no_topology) {
    std::cout << fmt::format("interfaces: {} touching label pairs\n", topo.interfaces.size());
    nlohmann::json ifs = nlohmann::json::array();
    for (const auto& i : topo.interfaces)
      ifs.push_back({{"a", i.a}, {"b", i.b}, {"faces", i.facets}, {"euler", i.complex.euler}});
    j["interfaces"] = ifs;
  }
  if (!a.json.empty()) {
    auto w = write_json(a.json, j);
    if (!w) return fail(w.error());
  }
  return kExitOk;
}

Register reg([](CLI::App& app, Context& ctx) {
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("info", "Describe a label image: geometry, labels, topology");
  c->add_option("IMAGE", a->input, "label image")->required();
  c->add_option("--json", a->json, "also write the description as JSON");
  c->add_option("--background", a->background, "background label");
  c->add_flag("--no-topology", a->no_topology, "skip the topological invariants");
  c->add_option("--nifti-frame", a->nifti_frame, "NIfTI: take the frame from the qform or the sform (default: ITK's choice)")
      ->check(CLI::IsMember({"qform", "sform"}));
  c->callback([a, &ctx] {
    ImageReadOptions ro;
    if (!a->nifti_frame.empty()) {
      auto nf = parse_nifti_frame(a->nifti_frame);
      if (!nf) {
        ctx.result = fail(nf.error());
        return;
      }
      ro.nifti_frame = *nf;
    }
    ImageReadInfo read_info;
    auto im = read_label_image(a->input, ro, &read_info);
    if (!im) {
      ctx.result = fail(im.error());
      return;
    }
    ctx.result = std::visit([&](const auto& image) { return info(image, *a, read_info); }, im.value());
  });
});
}  // namespace
}  // namespace hord::cli
