#include "surface/place_root.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "hord/error.hpp"
#include "hord/image.hpp"

namespace hord::surface {

template <int D>
octree::RootedGrid<D> place_root(const IsoGrid<D>& grid, Label background, double margin, int* root_level) {
  IVec<D> lo{}, hi{};
  lo.fill(std::numeric_limits<std::int64_t>::max());
  hi.fill(std::numeric_limits<std::int64_t>::min());
  // The labelled voxels' bounding box, on the native voxels (row by row
  // along axis 0), then on the grid: a resampling maps each axis monotonely
  // onto the native one, so the labelled cells' box is the preimage of the
  // native box's ends.
  const LabelImage<D>& image = *grid.image;
  const auto& lab = image.labels;
  bool any = false;
  const std::int64_t nx = image.dims[0], rows = static_cast<std::int64_t>(lab.size()) / nx;
  for (std::int64_t row = 0; row < rows; ++row) {
    const Label* l = lab.data() + row * nx;
    std::int64_t first = 0, last = nx - 1;
    while (first < nx && l[first] == background) ++first;
    if (first == nx) continue;
    while (l[last] == background) --last;
    any = true;
    lo[0] = std::min(lo[0], first), hi[0] = std::max(hi[0], last);
    std::int64_t r = row;
    for (int a = 1; a < D; ++a) {
      const std::int64_t j = r % image.dims[a];
      r /= image.dims[a];
      lo[a] = std::min(lo[a], j), hi[a] = std::max(hi[a], j);
    }
  }
  if (any && !grid.identity)
    for (int a = 0; a < D; ++a) {
      const auto& map = grid.map[a];
      const auto first = std::lower_bound(map.begin(), map.end(), lo[a]);
      const auto last = std::upper_bound(map.begin(), map.end(), hi[a]);
      lo[a] = first - map.begin(), hi[a] = (last - map.begin()) - 1;
    }
  if (!any) throw Failure("the image holds only background (label " + std::to_string(background) + ")");
  const auto m = static_cast<std::int64_t>(std::ceil(std::max(margin, 1.0)));
  std::int64_t extent = 0;
  for (int a = 0; a < D; ++a) extent = std::max(extent, hi[a] - lo[a] + 1 + 2 * m);
  int level = 0;
  while ((std::int64_t(1) << level) < extent) ++level;
  const int max_level = D == 3 ? 19 : 29;
  if (level > max_level)
    throw Failure("the image is too large for the tree (more than 2^" + std::to_string(max_level) + " voxels along an axis)");
  octree::RootedGrid<D> r;
  r.grid = &grid;
  r.background = background;
  for (int a = 0; a < D; ++a) {
    const std::int64_t slack = (std::int64_t(1) << level) - (hi[a] - lo[a] + 1);
    r.origin[a] = lo[a] - slack / 2;  // the object centred in the root
  }
  *root_level = level;
  return r;
}

template octree::RootedGrid<2> place_root(const IsoGrid<2>&, Label, double, int*);
template octree::RootedGrid<3> place_root(const IsoGrid<3>&, Label, double, int*);

}  // namespace hord::surface
