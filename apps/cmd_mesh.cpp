// `hord mesh`: declared with its final options; the meshing pipeline is not
// implemented yet, so it refuses instead of producing anything.
#include "cli.hpp"

namespace hord::cli {
namespace {
struct MeshArgs {
  std::string input, output, report;
  double angle = 15.0;
  double hausdorff = -1, h_im = -1, h_mi = -1;
  bool mm = false, no_decimate = false, quiet = false;
  int threads = 0;
  int background = 0;
};

Register reg([](CLI::App& app, Context& ctx) {
  auto args = std::make_shared<MeshArgs>();
  auto* c = app.add_subcommand("mesh", "Mesh a label image with tetrahedra (3D) or triangles (2D)");
  c->add_option("INPUT", args->input, "label image")->required();
  c->add_option("-o,--output", args->output, "output mesh (.vtu .msh .mesh .inp .stl .obj .ply)")->required();
  c->add_option("--angle", args->angle, "minimum dihedral (3D) or planar (2D) angle bound, degrees");
  auto* h = c->add_option("--hausdorff", args->hausdorff, "two-sided Hausdorff bound, both directions");
  c->add_option("--h-im", args->h_im, "bound on h(image, mesh)")->excludes(h);
  c->add_option("--h-mi", args->h_mi, "bound on h(mesh, image)")->excludes(h);
  c->add_flag("--mm", args->mm, "distances in world units instead of voxels");
  c->add_flag("--no-decimate", args->no_decimate, "keep the filled octree mesh");
  c->add_option("--threads", args->threads, "worker threads (0: all cores)");
  c->add_option("--background", args->background, "background label (not meshed)");
  c->add_option("--report", args->report, "write a JSON report");
  c->add_flag("-q,--quiet", args->quiet, "no progress output");
  c->callback([args, &ctx] { ctx.result = fail("mesh: not implemented yet (meshing lands with the octree, fill and decimation issues); no file written"); });
});
}  // namespace
}  // namespace hord::cli
