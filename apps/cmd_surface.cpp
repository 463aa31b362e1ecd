// `hord surface INPUT -o OUT`: the octree surface of HORD §3.1.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <chrono>
#include <iostream>

#include "cli.hpp"
#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"
#include "hord/progress.hpp"
#include "hord/surface.hpp"
#include "io_helpers.hpp"

namespace hord::cli {
namespace {
struct Args {
  std::string input, output, octree, report;
  std::optional<double> hausdorff, h_im, h_mi;
  bool mm = false, quiet = false;
  int background = 0;
};

Register reg([](CLI::App& app, Context& ctx) {
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("surface", "Build the waterproof octree surface (HORD §3.1)");
  c->add_option("INPUT", a->input, "3D label image")->required();
  c->add_option("-o,--output", a->output, "surface (.vtu .obj .ply .stl)")->required();
  auto* h = c->add_option("--hausdorff", a->hausdorff, "bound on both h(I,M) and h(M,I) (default 1 voxel)");
  c->add_option("--h-im", a->h_im, "bound on h(I,M)")->excludes(h);
  c->add_option("--h-mi", a->h_mi, "bound on h(M,I)")->excludes(h);
  c->add_flag("--mm", a->mm, "bounds in world units");
  c->add_option("--background", a->background, "background label");
  c->add_option("--octree", a->octree, "also write the octree leaves (.vtu)");
  c->add_option("--report", a->report, "write a JSON report");
  c->add_flag("-q,--quiet", a->quiet, "no progress output");
  c->callback([a, &ctx] {
    const auto t0 = std::chrono::steady_clock::now();
    auto im = read_label_image_3d(a->input);
    if (!im) {
      ctx.result = fail(im.error());
      return;
    }
    auto fmt_ok = mesh_format_from_path(a->output);
    if (!fmt_ok) {
      ctx.result = fail(fmt_ok.error());
      return;
    }
    SurfaceOptions o;
    o.h_im = a->hausdorff ? *a->hausdorff : a->h_im.value_or(1.0);
    o.h_mi = a->hausdorff ? *a->hausdorff : a->h_mi.value_or(1.0);
    o.mm = a->mm;
    o.background = static_cast<Label>(a->background);
    Progress progress(!a->quiet);
    o.progress = [&](const std::string& s, double f) { progress.update(s, f); };
    auto r = make_surface(*im, o);
    progress.finish();
    if (!r) {
      ctx.result = fail(a->input + ": " + r.error());
      return;
    }
    auto w = write_interfaces(r->surface, a->output);
    if (!w) {
      ctx.result = fail(w.error());
      return;
    }
    if (!a->octree.empty()) {
      auto wo = write_octree(*r, a->octree);
      if (!wo) {
        ctx.result = fail(wo.error());
        return;
      }
    }
    const auto& s = r->octree;
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << fmt::format("octree: {} leaves ({} with two materials), root 2^{}, {} rounds; leaves per level: {}\n",
                             s.leaves, s.two_material_leaves, s.root_level, s.rounds, fmt::join(s.leaves_per_level, " "));
    std::cout << fmt::format("splits: materials {}, manifold {}, local topology {}, faces {}, cycle {}, fidelity {}, "
                             "global topology {}, balance {}\n",
                             s.split_materials, s.split_manifold, s.split_interface, s.split_faces, s.split_cycle,
                             s.split_fidelity, s.split_verification, s.split_balance);
    std::cout << fmt::format("surface: {} triangles, {} points -> {}\n", r->surface.facets.size(), r->surface.points.size(), a->output);
    std::cout << "time:";
    for (const auto& [st, t] : r->seconds) std::cout << fmt::format(" {} {:.2f}s", st, t);
    std::cout << fmt::format(" (total {:.2f}s)\n", total);
    if (!a->report.empty()) {
      nlohmann::json j{{"leaves", s.leaves}, {"rounds", s.rounds}, {"leaves_per_level", s.leaves_per_level},
                       {"triangles", r->surface.facets.size()}, {"points", r->surface.points.size()},
                       {"seconds_total", total}};
      for (const auto& [st, t] : r->seconds) j["seconds"][st] = t;
      auto wr = write_json(a->report, j);
      if (!wr) ctx.result = fail(wr.error());
    }
  });
});
}  // namespace
}  // namespace hord::cli
