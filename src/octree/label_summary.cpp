#include "octree/label_summary.hpp"

#include <tbb/parallel_for.h>

namespace hord::octree {

template <int D>
LabelPyramid<D>::LabelPyramid(const RootedGrid<D>& grid, int root_level) : grid_(&grid), root_level_(root_level) {
  if (root_level < kBase) return;
  levels_.resize(static_cast<std::size_t>(root_level - kBase + 1));
  // Base level straight from the voxels.
  {
    const std::uint64_t n = std::uint64_t(1) << (D * (root_level - kBase));
    auto& base = levels_[0];
    base.resize(static_cast<std::size_t>(n));
    const std::int32_t side = 1 << kBase;
    tbb::parallel_for(tbb::blocked_range<std::uint64_t>(0, n, 256), [&](const auto& r) {
      for (std::uint64_t k = r.begin(); k != r.end(); ++k) {
        Point<D> a = demorton<D>(k);
        for (auto& x : a) x *= side;
        LabelSet s;
        Point<D> p{};
        const int total = 1 << (D * kBase);
        for (int c = 0; c < total && s.n < 3; ++c) {
          int r2 = c;
          for (int ax = 0; ax < D; ++ax) p[ax] = a[ax] + (r2 % side), r2 /= side;
          s.add(grid.at(p));
        }
        base[static_cast<std::size_t>(k)] = s;
      }
    });
  }
  for (int l = kBase + 1; l <= root_level; ++l) {
    const auto& lower = levels_[static_cast<std::size_t>(l - 1 - kBase)];
    auto& cur = levels_[static_cast<std::size_t>(l - kBase)];
    cur.resize(lower.size() >> D);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cur.size(), 1024), [&](const auto& r) {
      for (std::size_t k = r.begin(); k != r.end(); ++k) {
        LabelSet s;
        for (std::size_t c = 0; c < (std::size_t(1) << D); ++c) s.merge(lower[(k << D) + c]);
        cur[k] = s;
      }
    });
  }
}

template <int D>
LabelSet LabelPyramid<D>::query(const Point<D>& anchor, int level) const {
  if (level >= kBase) {
    const auto& lv = levels_[static_cast<std::size_t>(level - kBase)];
    Point<D> q = anchor;
    for (auto& x : q) x >>= level;
    return lv[static_cast<std::size_t>(morton<D>(q))];
  }
  LabelSet s;
  const std::int32_t side = 1 << level;
  Point<D> p{};
  const int total = 1 << (D * level);
  for (int c = 0; c < total; ++c) {
    int r = c;
    for (int ax = 0; ax < D; ++ax) p[ax] = anchor[ax] + (r % side), r /= side;
    s.add(grid_->at(p));
  }
  return s;
}

template class LabelPyramid<2>;
template class LabelPyramid<3>;

}  // namespace hord::octree
