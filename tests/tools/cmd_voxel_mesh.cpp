// hord_testtool voxel-mesh IMAGE -o MESH: the reference voxel mesher (6 Kuhn
// tetrahedra per voxel, 2 triangles per pixel), for measuring `hord check`.
#include <iostream>
#include <memory>

#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"
#include "support/voxel_mesher.hpp"
#include "testtool.hpp"

namespace {
struct Args {
  std::string input, output;
  int background = 0;
};
hord::testtool::Register reg([](CLI::App& app) {
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("voxel-mesh", "Mesh every non-background voxel with Kuhn tetrahedra");
  c->add_option("IMAGE", a->input)->required();
  c->add_option("-o,--output", a->output)->required();
  c->add_option("--background", a->background);
  c->callback([a] {
    auto im = hord::read_label_image(a->input);
    if (!im) throw std::runtime_error(im.error());
    std::visit(
        [&](const auto& image) {
          const auto mesh = hord::test::voxel_mesh(image, static_cast<hord::Label>(a->background));
          auto w = hord::write_mesh(mesh, a->output);
          if (!w) throw std::runtime_error(w.error());
          std::cout << mesh.points.size() << " points, " << mesh.cells.size() << " cells\n";
        },
        im.value());
  });
});
}  // namespace
