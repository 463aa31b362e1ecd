#include "fill/fill.hpp"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <unordered_map>

#include "geometry/predicates.hpp"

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
  // Leaves in parallel, each writing its own block; blocks concatenated in leaf order
  // so the result does not depend on the thread count.
  std::vector<std::vector<Tet>> per_leaf(t.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, t.size(), 64), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const auto& ls = an.leaf_labels[i];
      if (!keep_background && ls.n == 1 && ls.a == background) continue;
      const auto a = t.anchor(i);
      const std::int32_t s = t.leaf_size(i);
      const octree::Lattice<3> C{2 * a[0] + s, 2 * a[1] + s, 2 * a[2] + s};
      auto& out = per_leaf[i];
      for (const auto& sec : surface::leaf_sectors(t, an, i)) {
        if (!keep_background && sec.label == background) continue;
        Tet tet{{C, sec.centre, sec.v, sec.w}, sec.label};
        if (geom::orient3d(i3(tet.v[0]), i3(tet.v[1]), i3(tet.v[2]), i3(tet.v[3])) < 0) std::swap(tet.v[2], tet.v[3]);
        out.push_back(tet);
      }
    }
  });
  LatticeTets out;
  std::unordered_map<std::uint64_t, std::int32_t> index;
  for (const auto& block : per_leaf)
    for (const auto& tet : block) {
      std::array<std::int32_t, 4> ids{};
      for (int k = 0; k < 4; ++k) {
        auto [it, fresh] = index.emplace(pack(tet.v[static_cast<std::size_t>(k)]), static_cast<std::int32_t>(out.points.size()));
        if (fresh) out.points.push_back(tet.v[static_cast<std::size_t>(k)]);
        ids[static_cast<std::size_t>(k)] = it->second;
      }
      out.tets.push_back(ids);
      out.labels.push_back(tet.label);
    }
  return out;
}

}  // namespace hord::fill
