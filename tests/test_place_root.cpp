// place_root against the plain definition: the box of the grid's labelled
// cells (read cell by cell through the resampling), centred in the smallest
// power of two holding it with the margin. Random images, isotropic and
// anisotropic (resampled grids), 2D and 3D; an all-background image fails.
#include <gtest/gtest.h>

#include <random>

#include "check/boundary_elements.hpp"
#include "hord/error.hpp"
#include "surface/place_root.hpp"

using namespace hord;

namespace {

template <int D>
void random_images(std::uint32_t seed) {
  std::mt19937 rng(seed);
  int resampled = 0;
  for (int trial = 0; trial < 80; ++trial) {
    LabelImage<D> im;
    for (int a = 0; a < D; ++a) im.dims[a] = 1 + static_cast<std::int64_t>(rng() % (D == 3 ? 12 : 30));
    im.labels.assign(static_cast<std::size_t>(im.size()), 0);
    const int specks = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < specks; ++k) im.labels[rng() % im.labels.size()] = static_cast<Label>(1 + rng() % 3);
    if (trial % 2)
      for (int a = 0; a < D; ++a) im.frame.spacing[a] = 0.4 + 0.3 * static_cast<double>(rng() % 6);
    const IsoGrid<D> g = make_iso_grid(im);
    resampled += !g.identity;
    const double margin = static_cast<double>(rng() % 4);
    IVec<D> lo{}, hi{};
    lo.fill(1 << 30), hi.fill(-1);
    const auto lab = detail::grid_labels(g);
    for (std::int64_t k = 0; k < g.size(); ++k) {
      if (lab[static_cast<std::size_t>(k)] == 0) continue;
      std::int64_t t = k;
      for (int a = 0; a < D; ++a) {
        const std::int64_t j = t % g.dims[a];
        t /= g.dims[a];
        lo[a] = std::min(lo[a], j), hi[a] = std::max(hi[a], j);
      }
    }
    int level = -1;
    const auto r = surface::place_root<D>(g, 0, margin, &level);
    std::int64_t extent = 0;
    for (int a = 0; a < D; ++a) extent = std::max<std::int64_t>(extent, hi[a] - lo[a] + 1 + 2 * static_cast<std::int64_t>(std::max(margin, 1.0)));
    int want = 0;
    while ((std::int64_t(1) << want) < extent) ++want;
    ASSERT_EQ(level, want) << "trial " << trial;
    for (int a = 0; a < D; ++a)
      ASSERT_EQ(r.origin[a], lo[a] - ((std::int64_t(1) << want) - (hi[a] - lo[a] + 1)) / 2) << "trial " << trial << " axis " << a;
  }
  EXPECT_GT(resampled, 20);
  LabelImage<D> empty;
  empty.dims.fill(3);
  empty.labels.assign(static_cast<std::size_t>(empty.size()), 0);
  const IsoGrid<D> g = make_iso_grid(empty);
  int level = 0;
  EXPECT_THROW(surface::place_root<D>(g, 0, 1.0, &level), Failure);
}

}  // namespace

TEST(PlaceRoot, BoxOfTheLabelledCellsOnNativeAndResampledGrids3D) { random_images<3>(21); }
TEST(PlaceRoot, BoxOfTheLabelledCellsOnNativeAndResampledGrids2D) { random_images<2>(22); }
