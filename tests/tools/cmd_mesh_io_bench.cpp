// `hord_testtool mesh-io-bench --n N --dir DIR`: times write_mesh/read_mesh on
// the Kuhn mesh of an N^3 block of three labels (6 N^3 tetrahedra; N = 119
// gives 10.1 M) for each format, and checks the read-back mesh is identical.
#include <sys/resource.h>

#include <chrono>
#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "hord/mesh_io.hpp"
#include "support/voxel_mesher.hpp"
#include "testtool.hpp"

namespace hord::testtool {
namespace {

struct Args {
  int n = 119;
  std::string dir;
  std::vector<std::string> formats{"vtu", "msh41b", "msh41", "msh22b", "msh22", "mesh"};
  bool keep = false;
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Process CPU time (user + system): on a shared machine the wall clock also
// counts other jobs, while the writers and readers are single-threaded.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

Register reg([](CLI::App& app) {
  auto args = std::make_shared<Args>();
  auto* c = app.add_subcommand("mesh-io-bench", "Time mesh writers and readers on a big tetrahedral mesh");
  c->add_option("--n", args->n, "voxels per axis (6 n^3 tetrahedra)");
  c->add_option("--dir", args->dir, "scratch directory")->required();
  c->add_option("--formats", args->formats, "vtu msh41 msh41b msh22 msh22b mesh inp");
  c->add_flag("--keep", args->keep, "keep the files");
  c->callback([args] {
    const auto t0 = std::chrono::steady_clock::now();
    Image3 im;
    im.dims = {args->n, args->n, args->n};
    im.frame.spacing = {0.1, 0.2, 0.3};
    im.labels.resize(static_cast<std::size_t>(im.size()));
    for (std::int64_t k = 0; k < im.size(); ++k)
      im.labels[static_cast<std::size_t>(k)] = static_cast<Label>(1 + (k % args->n) * 3 / args->n);
    const Mesh<3> mesh = test::voxel_mesh(im);
    std::cout << fmt::format("mesh: {} points, {} tetrahedra (built in {:.2f} s)\n", mesh.points.size(),
                             mesh.cells.size(), seconds_since(t0));
    std::filesystem::create_directories(args->dir);
    for (const auto& f : args->formats) {
      MeshWriteOptions o;
      std::string ext = f;
      if (f.rfind("msh", 0) == 0) {
        ext = "msh";
        o.msh_version = f.substr(3, 2) == "22" ? 22 : 41;
        o.msh_binary = f.back() == 'b';
      }
      const std::string path = args->dir + "/bench_" + f + "." + ext;
      auto t = std::chrono::steady_clock::now();
      double c0 = cpu_seconds();
      auto w = write_mesh(mesh, path, o);
      const double tw = seconds_since(t), cw = cpu_seconds() - c0;
      if (!w) throw std::runtime_error(w.error());
      const auto bytes = std::filesystem::file_size(path);
      double tr = -1, cr = -1;
      bool same = false;
      if (ext != "inp") {
        t = std::chrono::steady_clock::now();
        c0 = cpu_seconds();
        auto r = read_mesh(path);
        tr = seconds_since(t);
        cr = cpu_seconds() - c0;
        if (!r) throw std::runtime_error(r.error());
        const auto& m = std::get<Mesh<3>>(*r);
        same = m.points == mesh.points && m.cells == mesh.cells && m.labels == mesh.labels;
      }
      std::cout << fmt::format("{:8} {:8.1f} MB  write {:5.2f} s (cpu {:5.2f})  read {:5.2f} s (cpu {:5.2f})  {}\n", f,
                               double(bytes) / 1e6, tw, cw, tr, cr,
                               ext == "inp" ? "" : (same ? "identical" : "DIFFERENT"));
      if (!args->keep) std::filesystem::remove(path);
      if (ext != "inp" && !same) throw std::runtime_error("read-back mesh differs for " + f);
    }
  });
});

}  // namespace
}  // namespace hord::testtool
