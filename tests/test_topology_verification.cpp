// Where hord mesh verifies the whole fill's topology (MeshOptions::
// topology_verification). Deferred (the default with verify), refinement
// skips it and the final check decides; on a mismatch the image is meshed
// again with refinement's verification. Both ways must give the same mesh
// when refinement's verification splits nothing (every input tried so far),
// and the second meshing must happen, and give that mesh, on a mismatch.
#include <gtest/gtest.h>

#include <random>

#include "hord/mesher.hpp"
#include "hord/phantom.hpp"
#include "support/random_images.hpp"

using namespace hord;

namespace {

template <class Image>
auto mesh(const Image& im, MeshOptions::TopologyVerification where, bool simulate_mismatch = false) {
  MeshOptions o;
  o.h_im = o.h_mi = 1.0;
  o.angle = 15.0;
  o.topology_verification = where;
  o.simulate_topology_mismatch = simulate_mismatch;
  auto r = make_mesh(im, o);
  EXPECT_TRUE(r.ok()) << r.error();
  return r.ok() ? std::move(*r) : decltype(std::move(*r)){};
}

template <class Result>
void expect_same_mesh(const Result& a, const Result& b, const std::string& what) {
  ASSERT_TRUE(a.verification && b.verification) << what;
  EXPECT_TRUE(a.verification->passed()) << what;
  EXPECT_TRUE(b.verification->passed()) << what;
  EXPECT_EQ(a.mesh.points, b.mesh.points) << what;
  EXPECT_EQ(a.mesh.cells, b.mesh.cells) << what;
  EXPECT_EQ(a.mesh.labels, b.mesh.labels) << what;
  EXPECT_EQ(a.filled_cells, b.filled_cells) << what;
}

using TV = MeshOptions::TopologyVerification;

TEST(TopologyVerification, DeferredGivesTheMeshOfRefinementVerificationOnPhantoms) {
  for (const char* name : {"nested", "linked_tori", "pinches", "cavity", "voronoi"}) {
    auto im = make_phantom(name, 28);
    ASSERT_TRUE(im.ok());
    const auto& image = std::get<Image3>(im.value());
    const auto deferred = mesh(image, TV::deferred), during = mesh(image, TV::refinement);
    expect_same_mesh(deferred, during, name);
    EXPECT_FALSE(deferred.reverified) << name;
    EXPECT_EQ(during.octree.split_verification, 0) << name;
    const auto j = to_json(deferred, MeshOptions{});
    EXPECT_EQ(j["topology_verification"]["where"], "final check");
  }
}

TEST(TopologyVerification, DeferredGivesTheMeshOfRefinementVerificationOnRandomImages) {
  for (unsigned trial = 0; trial < 10; ++trial) {
    std::mt19937 rng(trial);
    const Image3 im = test::random_balls(rng, 14 + static_cast<int>(trial % 4), 2 + static_cast<int>(trial % 3));
    expect_same_mesh(mesh(im, TV::deferred), mesh(im, TV::refinement), "random trial " + std::to_string(trial));
  }
}

TEST(TopologyVerification, AMismatchInTheFinalCheckMeshesAgainWithRefinementVerification) {
  auto im = make_phantom("linked_tori", 28);
  ASSERT_TRUE(im.ok());
  const auto& image = std::get<Image3>(im.value());
  const auto again = mesh(image, TV::deferred, true), during = mesh(image, TV::refinement);
  EXPECT_TRUE(again.reverified);
  EXPECT_FALSE(during.reverified);
  expect_same_mesh(again, during, "linked_tori");
  // Without verify there is no final check: refinement verifies.
  MeshOptions o;
  o.verify = false;
  o.simulate_topology_mismatch = true;
  auto r = make_mesh(image, o);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->reverified);
  EXPECT_EQ(to_json(*r, o)["topology_verification"]["where"], "refinement");
}

TEST(TopologyVerification, TwoDimensionsToo) {
  int tried = 0;
  for (const auto& p : phantom_catalogue()) {
    if (p.dim != 2) continue;
    auto im = make_phantom(p.name, 40);
    ASSERT_TRUE(im.ok());
    const auto& image = std::get<Image2>(im.value());
    expect_same_mesh(mesh(image, TV::deferred), mesh(image, TV::refinement), p.name);
    const auto again = mesh(image, TV::deferred, true);
    EXPECT_TRUE(again.reverified) << p.name;
    ++tried;
  }
  EXPECT_GT(tried, 0);
}

}  // namespace
