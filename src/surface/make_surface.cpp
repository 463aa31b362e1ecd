#include <chrono>

#include "hord/atomic_file.hpp"
#include "hord/iso_grid.hpp"
#include "hord/surface.hpp"
#include "io/mesh_io_impl.hpp"
#include "surface/refine.hpp"
#include "surface/tree_summary.hpp"

namespace hord {

Result<SurfaceResult> make_surface(const Image3& image, const SurfaceOptions& opt) {
  return catch_failure("surface", [&]() -> Result<SurfaceResult> {
    if (opt.h_im < 0 || opt.h_mi < 0) return Error{"surface: Hausdorff bounds must be >= 0"};
    const IsoGrid<3> iso = make_iso_grid(image);
    const surface::RefineOptions ro = surface::refine_options(opt, iso);
    const surface::Refined rf = surface::refine(iso, ro);
    SurfaceResult out;
    out.octree = surface::summarise_tree(rf);
    out.seconds = rf.stats.seconds;
    const auto& S = rf.surface;
    out.surface.points.resize(S.points.size());
    for (std::size_t i = 0; i < S.points.size(); ++i) out.surface.points[i] = iso.u_to_world(surface::lattice_to_u(rf.rooted, S.points[i]));
    out.surface.facets = S.tris;
    out.surface.sides.resize(S.sides.size());
    for (std::size_t i = 0; i < S.sides.size(); ++i) out.surface.sides[i] = {S.sides[i][0], S.sides[i][1]};
    // Leaves as boxes.
    for (std::size_t i = 0; i < rf.tree.size(); ++i) {
      const auto a = rf.tree.anchor(i);
      const std::int32_t s = rf.tree.leaf_size(i);
      std::array<std::int32_t, 8> cell{};
      for (int c = 0; c < 8; ++c) {
        octree::Lattice<3> p{2 * (a[0] + (c & 1) * s), 2 * (a[1] + ((c >> 1) & 1) * s), 2 * (a[2] + ((c >> 2) & 1) * s)};
        cell[static_cast<std::size_t>(c)] = static_cast<std::int32_t>(out.leaf_points.size());
        out.leaf_points.push_back(iso.u_to_world(surface::lattice_to_u(rf.rooted, p)));
      }
      out.leaf_cells.push_back(cell);
      out.leaf_level.push_back(rf.tree.levels[i]);
      out.leaf_materials.push_back(rf.analysis.leaf_labels[i].n);
    }
    return out;
  });
}

Result<void> write_octree(const SurfaceResult& r, const std::string& path) {
  return write_atomically(path, [&](const std::string& tmp) -> Result<void> {
    io::write_vtu_boxes<3>(r.leaf_points, r.leaf_cells, {{"level", r.leaf_level}, {"materials", r.leaf_materials}}, tmp);
    return {};
  });
}

}  // namespace hord
