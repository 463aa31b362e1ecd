// `hord check` end to end on small inputs: read_label_image (an INR file),
// read_mesh (.vtu, .msh or .mesh), then check_mesh with bounds requested, as
// apps/cmd_check.cpp does. Layout of the input:
//   byte 0       bits 0-1 mesh format (vtu, msh, mesh, vtu), bit 2 --native,
//                bit 3 --mm, bit 4 no topology, bit 5 no fidelity
//   bytes 1-2    n, the length of the image file (little endian)
//   n bytes      the image file (INR)
//   the rest     the mesh file
// Inputs beyond the sizes below are skipped: the harness is about the path
// from untrusted bytes to a report, not about the speed of big checks.
#include <variant>

#include "fuzz_common.hpp"
#include "hord/check.hpp"
#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"

namespace {
constexpr std::int64_t kMaxVoxels = 4096;
constexpr std::size_t kMaxCells = 2048, kMaxPoints = 4096;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hord;
  using namespace hord::fuzz;
  Bytes in(data, size);
  const std::uint8_t flags = in.byte();
  const std::size_t n = in.u16();
  if (n > in.left()) return 0;
  static const char* const kMeshNames[] = {"mesh.vtu", "mesh.msh", "mesh.mesh", "mesh.vtu"};
  const std::string image_path = write_scratch("image.inr", in.rest(), n);
  in.skip(n);
  const std::string mesh_path = write_scratch(kMeshNames[flags & 3], in.rest(), in.left());

  ImageReadOptions ro;
  ro.max_voxels = kMaxVoxels;
  auto image = read_label_image(image_path, ro);
  if (!image) {
    require_error_names_file(image.error(), image_path);
    return 0;
  }
  auto mesh = read_mesh(mesh_path);
  if (!mesh) {
    require_error_names_file(mesh.error(), mesh_path);
    return 0;
  }
  CheckOptions o;
  o.angle = 15.0;
  o.h_im = o.h_mi = 1.0;
  o.native = flags & 4;
  o.mm = flags & 8;
  o.topology = !(flags & 16);
  o.fidelity = !(flags & 32);
  std::visit(
      [&](const auto& im, const auto& m) {
        constexpr int DI = std::decay_t<decltype(im)>::dimension;
        constexpr int DM = std::decay_t<decltype(m)>::dimension;
        if constexpr (DI == DM) {
          if (m.cells.size() > kMaxCells || m.points.size() > kMaxPoints) return;
          const auto rep = catch_failure(mesh_path, [&] { return check_mesh(im, m, o); });
          if (!rep) {
            require_error_names_file(rep.error(), mesh_path);
            return;
          }
          // The report must be printable and serialisable whatever the input.
          require(!to_text(*rep).empty(), "empty text report");
          (void)to_json(*rep).dump();
          require(rep->passed() == rep->failures.empty(), "passed() disagrees with failures");
        }
      },
      image.value(), mesh.value());
  return 0;
}
