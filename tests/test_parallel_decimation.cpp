// The parallel decimation (decimate.cpp): blocks of one colour run at the same
// time, collapses reaching outside their block are deferred to shifted and
// larger blocks. The output must not depend on the number of threads, and
// every guarantee must hold whatever the block size.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <random>

#include "hord/mesher.hpp"
#include "hord/phantom.hpp"

using namespace hord;

namespace {

MeshOptions opts(double h, double angle, int block) {
  MeshOptions o;
  o.h_im = o.h_mi = h;
  o.angle = angle;
  o.decimate_block = block;
  return o;
}

MeshResult mesh_with_threads(const Image3& im, const MeshOptions& o, int threads) {
  tbb::global_control c(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  auto r = make_mesh(im, o);
  EXPECT_TRUE(r.ok()) << r.error();
  return r.ok() ? std::move(*r) : MeshResult{};
}

std::string failures(const CheckReport& r) {
  std::string s;
  for (const auto& f : r.failures) s += f + "\n";
  return s;
}

void expect_same_for_one_and_two_threads(const Image3& im, const MeshOptions& o, const std::string& what) {
  const auto a = mesh_with_threads(im, o, 1), b = mesh_with_threads(im, o, 2);
  ASSERT_TRUE(a.verification && b.verification) << what;
  EXPECT_TRUE(a.verification->passed()) << what << "\n" << failures(*a.verification);
  EXPECT_EQ(a.mesh.points, b.mesh.points) << what;
  EXPECT_EQ(a.mesh.cells, b.mesh.cells) << what;
  EXPECT_EQ(a.mesh.labels, b.mesh.labels) << what;
  EXPECT_EQ(a.decimation.accepted, b.decimation.accepted) << what;
  EXPECT_EQ(a.decimation.attempts, b.decimation.attempts) << what;
  EXPECT_EQ(a.decimation.deferred, b.decimation.deferred) << what;
}

Image3 random_image(unsigned trial) {
  const int n = 14 + static_cast<int>(trial % 6);
  Image3 im;
  im.dims = {n, n, n};
  im.labels.resize(static_cast<std::size_t>(n * n * n));
  const int cs = 1 + static_cast<int>(trial % 3);
  std::uniform_int_distribution<int> pick(0, 2 + static_cast<int>(trial % 3));
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        std::mt19937 cell(trial * 7717u + static_cast<unsigned>((x / cs) * 97 + (y / cs) * 13 + (z / cs)));
        im.labels[static_cast<std::size_t>(x + n * (y + n * z))] = static_cast<Label>(pick(cell));
      }
  return im;
}

}  // namespace

TEST(ParallelDecimation, SmallBlocksDeferAndStillHoldEveryGuarantee) {
  // Blocks of 8 voxels on 32^3 phantoms: many blocks, many collapses reach
  // outside their block and are deferred.
  for (const char* name : {"nested", "voronoi", "linked_tori", "pinches", "cavity"}) {
    auto im = make_phantom(name, 32);
    ASSERT_TRUE(im.ok());
    const auto r = mesh_with_threads(std::get<Image3>(im.value()), opts(1.0, 15.0, 8), 2);
    ASSERT_TRUE(r.verification.has_value());
    EXPECT_TRUE(r.verification->passed()) << name << "\n" << failures(*r.verification);
    EXPECT_GT(r.decimation.deferred, 0) << name << ": the block interfaces were never exercised";
    // As small as with one block for the whole image (within 15%).
    const auto whole = mesh_with_threads(std::get<Image3>(im.value()), opts(1.0, 15.0, 1024), 2);
    EXPECT_LE(static_cast<double>(r.mesh.cells.size()), 1.15 * static_cast<double>(whole.mesh.cells.size()))
        << name << ": " << r.mesh.cells.size() << " vs " << whole.mesh.cells.size();
    EXPECT_LT(r.mesh.cells.size(), static_cast<std::size_t>(r.filled_cells)) << name;
  }
}

TEST(ParallelDecimation, OneAndTwoThreadsGiveTheSameMeshOnPhantoms) {
  for (const char* name : {"nested", "voronoi", "torus", "pinches"})
    for (int block : {8, 16, 32}) {
      auto im = make_phantom(name, 28);
      ASSERT_TRUE(im.ok());
      expect_same_for_one_and_two_threads(std::get<Image3>(im.value()), opts(1.0, 15.0, block),
                                          std::string(name) + " block " + std::to_string(block));
    }
}

TEST(ParallelDecimation, OneAndTwoThreadsGiveTheSameMeshOnRandomImages) {
  for (unsigned trial = 0; trial < 8; ++trial)
    expect_same_for_one_and_two_threads(random_image(trial), opts(static_cast<double>(trial % 3), trial % 2 ? 15.0 : 19.47, 8),
                                        "random trial " + std::to_string(trial));
}

TEST(ParallelDecimation, BlockSizeChangesOrderNotGuarantees) {
  auto im = make_phantom("voronoi", 32);
  ASSERT_TRUE(im.ok());
  std::vector<std::size_t> sizes;
  for (int block : {8, 16, 64}) {
    const auto r = mesh_with_threads(std::get<Image3>(im.value()), opts(2.0, 15.0, block), 2);
    ASSERT_TRUE(r.verification.has_value());
    EXPECT_TRUE(r.verification->passed()) << "block " << block << "\n" << failures(*r.verification);
    sizes.push_back(r.mesh.cells.size());
  }
  // Different orders reach similar sizes (within 15%).
  for (auto n : sizes) EXPECT_LE(static_cast<double>(n), 1.15 * static_cast<double>(sizes.back()));
}
