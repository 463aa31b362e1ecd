#include "fill/fill_2d.hpp"

#include <unordered_map>

namespace hord::fill {

LatticeTris fill_quadtree(const octree::LinearTree<2>& tree, const surface::Analysis2& an, Label background,
                          bool keep_background) {
  LatticeTris out;
  std::unordered_map<std::uint64_t, std::int32_t> index;
  auto id = [&](const octree::Lattice<2>& p) {
    const std::uint64_t k = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(p[1])) << 32) | static_cast<std::uint32_t>(p[0]);
    auto [it, fresh] = index.emplace(k, static_cast<std::int32_t>(out.points.size()));
    if (fresh) out.points.push_back(p);
    return it->second;
  };
  for (std::size_t i = 0; i < tree.size(); ++i) {
    const auto c = surface::leaf_centre(tree, i);
    for (std::size_t k = an.first[i]; k < an.first[i + 1]; ++k) {
      const auto& pc = an.pieces[k];
      if (pc.inner == background && !keep_background) continue;
      out.tris.push_back({id(c), id(pc.from), id(pc.to)});
      out.labels.push_back(pc.inner);
    }
  }
  return out;
}

}  // namespace hord::fill
