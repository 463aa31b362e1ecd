// hord_testtool octree-mesh IMAGE -o MESH --hausdorff H: refine + fill, for
// developing and measuring the mesher before `hord mesh` is wired.
#include <iostream>
#include <memory>

#include "fill/fill.hpp"
#include "hord/image_io.hpp"
#include "hord/iso_grid.hpp"
#include "hord/mesh_io.hpp"
#include "surface/refine.hpp"
#include "testtool.hpp"

namespace {
struct Args {
  std::string input, output;
  double h = 1.0;
};
hord::testtool::Register reg([](CLI::App& app) {
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("octree-mesh", "Refine and fill (no decimation)");
  c->add_option("IMAGE", a->input)->required();
  c->add_option("-o,--output", a->output)->required();
  c->add_option("--hausdorff", a->h);
  c->callback([a] {
    auto im = hord::read_label_image_3d(a->input);
    if (!im) throw std::runtime_error(im.error());
    const auto iso = hord::make_iso_grid(*im);
    hord::surface::RefineOptions ro;
    ro.h_im = ro.h_mi = a->h;
    const auto rf = hord::surface::refine(iso, ro);
    const auto lt = hord::fill::fill_octree(rf.tree, rf.analysis, 0, false);
    hord::Mesh<3> m;
    m.frame = iso.frame;
    for (const auto& p : lt.points) m.points.push_back(iso.u_to_world(rf.rooted.to_u(p)));
    m.cells = lt.tets;
    for (auto l : lt.labels) m.labels.push_back(l);
    auto w = hord::write_mesh(m, a->output);
    if (!w) throw std::runtime_error(w.error());
    std::cout << rf.tree.size() << " leaves, " << rf.surface.tris.size() << " surface triangles, " << m.cells.size()
              << " tetrahedra, " << rf.stats.rounds << " rounds\n";
  });
});
}  // namespace
