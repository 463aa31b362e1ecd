// image_faces against a brute-force scan of every lattice face: random label
// images, mostly background (whole rows of background are skipped by the
// fast path), with labels touching the grid's sides, in 2D and 3D, on the
// native voxels and on a resampled (anisotropic) grid; the same list in the
// same order whatever the thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <random>
#include <tuple>

#include "check/boundary_elements.hpp"
#include "hord/iso_grid.hpp"

using namespace hord;
using namespace hord::detail;

namespace {

template <int D>
std::vector<ImageFace<D>> brute(const IsoGrid<D>& g, const std::vector<Label>& lab, Label background) {
  auto at = [&](IVec<D> i) {
    std::int64_t k = 0;
    for (int a = D - 1; a >= 0; --a) {
      if (i[a] < 0 || i[a] >= g.dims[a]) return background;
      k = k * g.dims[a] + i[a];
    }
    return lab[static_cast<std::size_t>(k)];
  };
  std::vector<ImageFace<D>> out;
  IVec<D> p{};
  std::int64_t total = 1;
  for (int a = 0; a < D; ++a) total *= g.dims[a] + 1;
  for (std::int64_t k = 0; k < total; ++k) {
    std::int64_t t = k;
    for (int a = 0; a < D; ++a) p[a] = t % (g.dims[a] + 1), t /= g.dims[a] + 1;
    for (int a = 0; a < D; ++a) {
      bool ok = true;
      for (int b = 0; b < D; ++b)
        if (b != a && p[b] >= g.dims[b]) ok = false;
      if (!ok) continue;
      IVec<D> q = p;
      q[a] -= 1;
      const Label below = at(q), above = at(p);
      if (below != above) out.push_back({below, above, a, p});
    }
  }
  std::sort(out.begin(), out.end(), [](const ImageFace<D>& x, const ImageFace<D>& y) {
    return std::tie(x.p, x.axis) < std::tie(y.p, y.axis);
  });
  return out;
}

template <int D>
bool same(const std::vector<ImageFace<D>>& x, const std::vector<ImageFace<D>>& y) {
  if (x.size() != y.size()) return false;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (x[i].below != y[i].below || x[i].above != y[i].above || x[i].axis != y[i].axis || x[i].p != y[i].p) return false;
  return true;
}

template <int D>
void random_images(std::uint32_t seed) {
  std::mt19937 rng(seed);
  int faces = 0;
  for (int trial = 0; trial < 60; ++trial) {
    LabelImage<D> im;
    for (int a = 0; a < D; ++a) im.dims[a] = 1 + static_cast<std::int64_t>(rng() % (D == 3 ? 9 : 20));
    im.labels.assign(static_cast<std::size_t>(im.size()), 0);
    const auto density = 1 + static_cast<unsigned>(rng() % 6);  // labelled voxels in 1/2 .. 1/12 of the box
    for (auto& l : im.labels)
      if (rng() % (2 * density) == 0) l = static_cast<Label>(1 + rng() % 3);
    if (trial % 5 == 0)
      for (int a = 0; a < D; ++a) im.frame.spacing[a] = 0.5 + 0.5 * static_cast<double>(rng() % 4);  // resampled grid
    const IsoGrid<D> g = make_iso_grid(im);
    std::vector<Label> storage;
    const auto& lab = grid_labels(g, storage);
    for (Label background : {Label(0), Label(1)}) {
      const auto want = brute<D>(g, lab, background);
      faces += static_cast<int>(want.size());
      ASSERT_TRUE(same<D>(image_faces<D>(g, lab, background), want)) << "trial " << trial << " background " << background;
      tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      ASSERT_TRUE(same<D>(image_faces<D>(g, lab, background), want)) << "one thread, trial " << trial;
    }
  }
  EXPECT_GT(faces, 1000);
}

}  // namespace

TEST(ImageFaces, RandomSparseImagesGiveEveryFaceIn3D) { random_images<3>(7); }
TEST(ImageFaces, RandomSparseImagesGiveEveryFaceIn2D) { random_images<2>(8); }
