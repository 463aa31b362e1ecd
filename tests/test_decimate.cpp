// Decimation (HORD §3.3): every guarantee holds after it, on phantoms and
// random images, for several angles and bounds; it really decimates; it is
// deterministic.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <random>

#include "hord/mesher.hpp"
#include "hord/image_io.hpp"
#include "hord/phantom.hpp"
#include "support/paths.hpp"

using namespace hord;

namespace {
MeshOptions opts(double h, double angle) {
  MeshOptions o;
  o.h_im = o.h_mi = h;
  o.angle = angle;
  return o;
}
std::string failures(const CheckReport& r) {
  std::string s;
  for (const auto& f : r.failures) s += f + "\n";
  return s;
}
void expect_pass(const Image3& im, double h, double angle, const std::string& what) {
  auto r = make_mesh(im, opts(h, angle));
  ASSERT_TRUE(r.ok()) << what << ": " << r.error();
  ASSERT_TRUE(r->verification.has_value());
  EXPECT_TRUE(r->verification->passed()) << what << " H=" << h << " angle=" << angle << "\n" << failures(*r->verification);
  if (!r->verification->passed()) {
    std::string name = what;
    for (auto& ch : name)
      if (ch == ' ') ch = '_';
    (void)write_label_image(im, test::tmp_path(name + ".nii.gz"));  // for reproduction
  }
  EXPECT_LE(static_cast<std::int64_t>(r->mesh.cells.size()), r->filled_cells);
}
}  // namespace

TEST(Decimate, PhantomsAllBounds) {
  for (const auto& p : phantom_catalogue()) {
    if (p.dim != 3) continue;
    auto im = make_phantom(p.name, 20);
    for (double h : {0.0, 1.0, 2.0}) expect_pass(std::get<Image3>(im.value()), h, 15.0, p.name);
  }
}

TEST(Decimate, Angles) {
  for (const char* name : {"ball", "voronoi", "pinches", "linked_tori"}) {
    auto im = make_phantom(name, 20);
    for (double a : {10.0, 19.47, 30.0}) expect_pass(std::get<Image3>(im.value()), 1.0, a, name);
  }
}

TEST(Decimate, RandomImages) {
  std::mt19937 rng(99);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 8 + trial % 5;
    Image3 im;
    im.dims = {n, n, n};
    im.labels.resize(static_cast<std::size_t>(n * n * n));
    const int cs = 1 + trial % 3;
    std::uniform_int_distribution<int> pick(0, 1 + trial % 3);
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          std::mt19937 cell(static_cast<unsigned>(trial * 1543 + (x / cs) * 97 + (y / cs) * 13 + (z / cs)));
          im.labels[static_cast<std::size_t>(x + n * (y + n * z))] = static_cast<Label>(pick(cell));
        }
    bool any = false;
    for (auto l : im.labels) any |= l != 0;
    if (!any) continue;
    const double h = static_cast<double>(trial % 3);
    const double angle = trial % 2 ? 15.0 : 19.47;
    expect_pass(im, h, angle, "random trial " + std::to_string(trial));
  }
}

TEST(Decimate, ReallyDecimates) {
  auto im = make_phantom("nested", 32);
  auto r = make_mesh(std::get<Image3>(im.value()), opts(2.0, 15.0));
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->verification->passed());
  EXPECT_LE(4 * static_cast<std::int64_t>(r->mesh.cells.size()), r->filled_cells)
      << r->mesh.cells.size() << " of " << r->filled_cells;
}

TEST(Decimate, ExactBoundaryStaysExact) {
  auto im = make_phantom("torus", 20);
  auto r = make_mesh(std::get<Image3>(im.value()), opts(0.0, 15.0));
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->verification->passed()) << failures(*r->verification);
  EXPECT_EQ(r->verification->fidelity.worst_mesh_to_image.hi, 0.0);
  EXPECT_LE(r->verification->fidelity.worst_image_to_mesh.hi, 0.01);
  EXPECT_LT(static_cast<std::int64_t>(r->mesh.cells.size()), r->filled_cells);
}

TEST(Decimate, IdenticalForOneAndTwoThreads) {
  auto im = make_phantom("voronoi", 20);
  const auto& image = std::get<Image3>(im.value());
  Mesh<3> a, b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    a = make_mesh(image, opts(1.0, 15.0))->mesh;
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    b = make_mesh(image, opts(1.0, 15.0))->mesh;
  }
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.cells, b.cells);
  EXPECT_EQ(a.labels, b.labels);
}
