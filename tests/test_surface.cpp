// The octree surface (HORD §3.1): watertight, within the two-sided bounds per
// material, interface topology equal to the image's; on phantoms, on every
// 2x2x2 three-label block and on random blocks.
#include <gtest/gtest.h>

#include <random>

#include "hord/phantom.hpp"
#include "hord/surface.hpp"
#include "support/random_images.hpp"
#include "support/surface_checks.hpp"

using namespace hord;

namespace {

void expect_good(const Image3& im, double h, const std::string& what) { test::expect_surface_good(im, h, what, false); }

Image3 block(int n, const std::vector<Label>& labels, int pad) {
  Image3 im;
  const int N = n + 2 * pad;
  im.dims = {N, N, N};
  im.labels.assign(static_cast<std::size_t>(N) * N * N, 0);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        im.labels[static_cast<std::size_t>((x + pad) + N * ((y + pad) + N * (z + pad)))] =
            labels[static_cast<std::size_t>(x + n * (y + n * z))];
  return im;
}

}  // namespace

TEST(Surface, Phantoms) {
  for (const auto& p : phantom_catalogue()) {
    if (p.dim != 3) continue;
    auto im = make_phantom(p.name, 28);
    ASSERT_TRUE(im.ok());
    for (double h : {0.0, 1.0, 2.0, 4.0}) expect_good(std::get<Image3>(im.value()), h, p.name);
  }
}

TEST(Surface, EveryTwoByTwoByTwoBlockOfThreeLabels) {
  // Labels 0 (background), 1, 2 in a 2x2x2 block inside background.
  std::vector<Label> l(8);
  for (int code = 0; code < 6561; ++code) {
    int c = code;
    for (auto& x : l) x = static_cast<Label>(c % 3), c /= 3;
    const Image3 im = block(2, l, 2);
    bool any = false;
    for (auto x : l) any |= x != 0;
    if (!any) continue;
    SurfaceOptions o;
    o.h_im = o.h_mi = 1.0;
    auto r = make_surface(im, o);
    ASSERT_TRUE(r.ok()) << r.error();
    const auto ck = test::check_surface(im, r->surface);
    ASSERT_TRUE(ck.ok(1.0, 0.01)) << "block code " << code << ": " << ck.summary();
  }
}

TEST(Surface, RandomBlocks) {
  std::mt19937 rng(2024);
  for (int n : {3, 4}) {
    for (int trial = 0; trial < 150; ++trial) {
      const int labels = 2 + trial % 2;  // two or three materials besides background
      std::uniform_int_distribution<int> pick(0, labels);
      std::vector<Label> l(static_cast<std::size_t>(n * n * n));
      for (auto& x : l) x = static_cast<Label>(pick(rng));
      const Image3 im = block(n, l, 3);
      const double h = static_cast<double>(trial % 3);
      expect_good(im, h, "random block n=" + std::to_string(n) + " trial " + std::to_string(trial));
    }
  }
}

TEST(Surface, RandomImages) {
  // Smooth random label fields (thresholded sums of bumps): realistic shapes
  // with junctions, thin parts and holes.
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Image3 im = test::random_balls(rng, 16, 3);
    for (double h : {0.0, 1.0, 2.0}) expect_good(im, h, "random image " + std::to_string(trial));
  }
}

TEST(Surface, ChecksCanFail) {
  auto im = make_phantom("torus", 24);
  const auto& image = std::get<Image3>(im.value());
  SurfaceOptions o;
  auto r = make_surface(image, o);
  ASSERT_TRUE(r.ok());
  auto s = r->surface;
  s.facets.pop_back();
  s.sides.pop_back();
  const auto c = test::check_surface(image, s);
  EXPECT_GT(c.open_edges, 0);
  EXPECT_FALSE(c.topology_mismatches.empty());
  auto t = r->surface;
  for (auto& p : t.points) p[0] += 3.0;
  EXPECT_GT(test::check_surface(image, t).h_mi, 2.0);
}
