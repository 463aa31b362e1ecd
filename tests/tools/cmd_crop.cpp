// hord_testtool crop IMAGE -o OUT --lo X,Y,Z --size X,Y,Z [--step S] [--upsample K]:
// a box of a 3D label image with its world frame (for profiling and benchmarks
// on parts of aal), optionally subsampled (every S-th voxel) and then refined
// (each voxel K times per axis, nearest neighbour, same world box: the scale
// row of bench/run_benchmark.sh).
#include <iostream>
#include <memory>

#include "hord/image_io.hpp"
#include "support/crop.hpp"
#include "support/upsample.hpp"
#include "testtool.hpp"

namespace {
struct Args {
  std::string input, output;
  std::vector<std::int64_t> lo{0, 0, 0}, size;
  int step = 1;
  int upsample = 1;
};
hord::testtool::Register reg([](CLI::App& app) {
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("crop", "Write a box of a 3D label image, keeping its world frame");
  c->add_option("IMAGE", a->input)->required();
  c->add_option("-o,--output", a->output)->required();
  c->add_option("--lo", a->lo, "lowest voxel, 3 integers")->expected(3)->delimiter(',');
  c->add_option("--size", a->size, "voxels per axis, 3 integers (default: to the end)")->expected(3)->delimiter(',');
  c->add_option("--step", a->step, "keep every STEP-th voxel per axis (spacing times STEP): a smaller image of the same anatomy")
      ->check(CLI::PositiveNumber);
  c->add_option("--upsample", a->upsample,
                "repeat each voxel K times per axis (spacing / K, same world box; after --step): a larger image of the same anatomy")
      ->check(CLI::PositiveNumber);
  c->callback([a] {
    auto im = hord::read_label_image_3d(a->input);
    if (!im) throw std::runtime_error(im.error());
    if (a->size.empty())
      for (int k = 0; k < 3; ++k) a->size.push_back(im->dims[static_cast<std::size_t>(k)] - a->lo[static_cast<std::size_t>(k)]);
    auto out = hord::test::crop(*im, {a->lo[0], a->lo[1], a->lo[2]}, {a->size[0], a->size[1], a->size[2]});
    if (a->step > 1) {
      hord::Image3 s;
      s.frame = out.frame;
      for (int k = 0; k < 3; ++k) s.dims[static_cast<std::size_t>(k)] = (out.dims[static_cast<std::size_t>(k)] + a->step - 1) / a->step;
      // Voxel i of the result is voxel step * i: same origin, spacing times step.
      for (int k = 0; k < 3; ++k) s.frame.spacing[static_cast<std::size_t>(k)] *= a->step;
      s.labels.reserve(static_cast<std::size_t>(s.size()));
      for (std::int64_t z = 0; z < s.dims[2]; ++z)
        for (std::int64_t y = 0; y < s.dims[1]; ++y)
          for (std::int64_t x = 0; x < s.dims[0]; ++x) s.labels.push_back(out.at({a->step * x, a->step * y, a->step * z}));
      out = std::move(s);
    }
    if (a->upsample > 1) out = hord::test::upsample(out, a->upsample);
    auto w = hord::write_label_image(out, a->output);
    if (!w) throw std::runtime_error(w.error());
    std::cout << out.dims[0] << "x" << out.dims[1] << "x" << out.dims[2] << "\n";
  });
});
}  // namespace
