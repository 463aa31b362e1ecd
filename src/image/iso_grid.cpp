#include "hord/iso_grid.hpp"

#include <algorithm>
#include <cmath>

namespace hord {

double native_ratio(double spacing, double cell) {
  const double r = spacing / cell;
  const double n = std::round(r);
  return std::abs(r - n) <= 1e-6 * r ? n : r;
}

template <int D>
IsoGrid<D> make_iso_grid(const LabelImage<D>& image) {
  IsoGrid<D> g;
  g.image = &image;
  g.cell = image.frame.min_spacing();
  g.identity = image.frame.isotropic();
  Vec<D> origin_index{};
  for (int a = 0; a < D; ++a) {
    const double r = g.identity ? 1.0 : native_ratio(image.frame.spacing[a], g.cell);  // native voxel in cells
    g.ratio[a] = r;
    g.dims[a] = g.identity ? image.dims[a] : std::max<std::int64_t>(1, std::llround(static_cast<double>(image.dims[a]) * r));
    if (!g.identity) {
      g.map[a].resize(static_cast<std::size_t>(g.dims[a]));
      for (std::int64_t j = 0; j < g.dims[a]; ++j) {
        const auto i = static_cast<std::int64_t>(std::floor((static_cast<double>(j) + 0.5) / r));
        g.map[a][static_cast<std::size_t>(j)] = static_cast<std::int32_t>(std::min(i, image.dims[a] - 1));
      }
    }
    // Centre of iso cell 0 in native index coordinates: corner (-½) plus half a cell.
    origin_index[a] = -0.5 + 0.5 / r;
  }
  g.frame = image.frame;
  g.frame.origin = image.frame.to_world(origin_index);
  g.frame.spacing.fill(g.cell);
  return g;
}

template IsoGrid<2> make_iso_grid(const LabelImage<2>&);
template IsoGrid<3> make_iso_grid(const LabelImage<3>&);

}  // namespace hord
