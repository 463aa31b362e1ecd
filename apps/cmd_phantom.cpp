// `hord phantom NAME -o FILE [--size N]`: write a built-in synthetic label image.
#include <fmt/format.h>

#include <iostream>

#include "cli.hpp"
#include "hord/image_io.hpp"
#include "hord/phantom.hpp"

namespace hord::cli {
namespace {
struct Args {
  std::string name, output;
  int size = 0;
  bool list = false;
};

Register reg([](CLI::App& app, Context& ctx) {
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("phantom", "Write a built-in synthetic label image (see --list)");
  c->add_option("NAME", a->name, "phantom name");
  c->add_option("-o,--output", a->output, "output image (.nii, .nii.gz, .inr, .inr.gz)");
  c->add_option("--size", a->size, "voxels along the longest axis (default: the phantom's own)");
  c->add_flag("--list", a->list, "list the phantoms");
  c->callback([a, &ctx] {
    if (a->list || a->name.empty()) {
      for (const auto& p : phantom_catalogue())
        std::cout << fmt::format("{:<12} {}D, default size {:>3}: {}\n", p.name, p.dim, p.default_size, p.description);
      if (!a->list) ctx.result = fail("phantom: give a NAME and -o FILE");
      return;
    }
    if (a->output.empty()) {
      ctx.result = fail("phantom: -o FILE is required");
      return;
    }
    auto im = make_phantom(a->name, a->size);
    if (!im) {
      ctx.result = fail(im.error());
      return;
    }
    Result<void> w = std::visit([&](const auto& image) { return write_label_image(image, a->output); }, im.value());
    if (!w) ctx.result = fail(w.error());
  });
});
}  // namespace
}  // namespace hord::cli
