// Is a set of closed quads (voxel faces) a disk? Used for the single manifold
// condition. Vertex ids are arbitrary integers; quads are in cyclic order.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

namespace hord::surface {

struct DiskTest {
  bool disk = false;
  const char* why = "";  // the first property that failed
};

// Connected, every edge in at most two quads, manifold at every vertex (the
// quads around it form one fan), exactly one boundary cycle, χ = 1. With the
// rim predicates, additionally a *properly embedded* disk: an edge lies on the
// rim (the cube surface) exactly when it is a boundary edge of the disk, and no
// interior vertex of the disk touches the rim.
struct Rim {
  std::function<bool(std::int64_t, std::int64_t)> edge;
  std::function<bool(std::int64_t)> vertex;
};
DiskTest disk_test(const std::vector<std::array<std::int64_t, 4>>& quads, const Rim* rim = nullptr);

// The same for segments in 2D: one simple arc (open chain); with `on_rim`, its
// two ends (and only they) lie on the rim.
DiskTest arc_test(const std::vector<std::array<std::int64_t, 2>>& segments,
                  const std::function<bool(std::int64_t)>& on_rim = nullptr);

}  // namespace hord::surface
