#include "fill/fill.hpp"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "geometry/predicates.hpp"
#include "util/flat_key_index.hpp"

namespace hord::fill {

namespace {
struct Tet {
  std::array<octree::Lattice<3>, 4> v;
  Label label;
};
std::uint64_t pack(const octree::Lattice<3>& p) {
  return static_cast<std::uint64_t>(p[0]) | static_cast<std::uint64_t>(p[1]) << 21 | static_cast<std::uint64_t>(p[2]) << 42;
}
geom::I3 i3(const octree::Lattice<3>& p) { return {p[0], p[1], p[2]}; }
}  // namespace

LatticeTets fill_octree(const surface::LinearTree<3>& t, const surface::Analysis& an, Label background,
                        bool keep_background) {
  // Leaves in parallel, a chunk at a time, each leaf writing its own block;
  // blocks appended in leaf order, so the result does not depend on the thread
  // count. Chunks bound the memory of the blocks (full coordinates per
  // tetrahedron, 3.5 times the final arrays) to a chunk's worth.
  constexpr std::size_t kChunk = 16384;
  LatticeTets out;
  util::FlatKeyIndex index;  // point ids by packed lattice key (21-bit fields: never all bits set)
  std::vector<std::vector<Tet>> per_leaf(std::min(kChunk, t.size()));
  for (std::size_t first = 0; first < t.size(); first += kChunk) {
    const std::size_t last = std::min(t.size(), first + kChunk);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(first, last, 64), [&](const auto& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        auto& block = per_leaf[i - first];
        block.clear();
        const auto& ls = an.leaf_labels[i];
        if (!keep_background && ls.n == 1 && ls.a == background) continue;
        const auto a = t.anchor(i);
        const std::int32_t s = t.leaf_size(i);
        const octree::Lattice<3> C{2 * a[0] + s, 2 * a[1] + s, 2 * a[2] + s};
        for (const auto& sec : surface::leaf_sectors(t, an, i)) {
          if (!keep_background && sec.label == background) continue;
          Tet tet{{C, sec.centre, sec.v, sec.w}, sec.label};
          if (geom::orient3d(i3(tet.v[0]), i3(tet.v[1]), i3(tet.v[2]), i3(tet.v[3])) < 0) std::swap(tet.v[2], tet.v[3]);
          block.push_back(tet);
        }
      }
    });
    for (std::size_t i = first; i < last; ++i)
      for (const auto& tet : per_leaf[i - first]) {
        std::array<std::int32_t, 4> ids{};
        for (int k = 0; k < 4; ++k) {
          bool fresh = false;
          ids[static_cast<std::size_t>(k)] =
              index.find_or_add(pack(tet.v[static_cast<std::size_t>(k)]), static_cast<std::int32_t>(out.points.size()), fresh);
          if (fresh) out.points.push_back(tet.v[static_cast<std::size_t>(k)]);
        }
        out.tets.push_back(ids);
        out.labels.push_back(tet.label);
      }
  }
  return out;
}

}  // namespace hord::fill
