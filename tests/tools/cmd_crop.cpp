// hord_testtool crop IMAGE -o OUT --lo X,Y,Z --size X,Y,Z: a box of a 3D label
// image with its world frame (for profiling and benchmarks on parts of aal).
#include <iostream>
#include <memory>

#include "hord/image_io.hpp"
#include "support/crop.hpp"
#include "testtool.hpp"

namespace {
struct Args {
  std::string input, output;
  std::vector<std::int64_t> lo, size;
};
hord::testtool::Register reg([](CLI::App& app) {
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("crop", "Write a box of a 3D label image, keeping its world frame");
  c->add_option("IMAGE", a->input)->required();
  c->add_option("-o,--output", a->output)->required();
  c->add_option("--lo", a->lo, "lowest voxel, 3 integers")->required()->expected(3)->delimiter(',');
  c->add_option("--size", a->size, "voxels per axis, 3 integers")->required()->expected(3)->delimiter(',');
  c->callback([a] {
    auto im = hord::read_label_image_3d(a->input);
    if (!im) throw std::runtime_error(im.error());
    const auto out = hord::test::crop(*im, {a->lo[0], a->lo[1], a->lo[2]}, {a->size[0], a->size[1], a->size[2]});
    auto w = hord::write_label_image(out, a->output);
    if (!w) throw std::runtime_error(w.error());
    std::cout << out.dims[0] << "x" << out.dims[1] << "x" << out.dims[2] << "\n";
  });
});
}  // namespace
