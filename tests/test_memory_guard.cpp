// The memory guard of `hord mesh` (src/pipeline/memory_estimate.*): the
// counts it is built on, the refusal rule, and the CLI's exit 2 without output.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hord/image_io.hpp"
#include "hord/phantom.hpp"
#include "pipeline/memory_estimate.hpp"
#include "support/paths.hpp"
#include "support/run.hpp"

using namespace hord;

namespace {

// Boundary cells counted the slow way: any face neighbour (outside = background) differs.
template <int D>
std::int64_t brute_boundary(const LabelImage<D>& im, Label bg) {
  std::int64_t b = 0;
  for (std::int64_t k = 0; k < im.size(); ++k) {
    IVec<D> i{};
    std::int64_t r = k;
    for (int a = 0; a < D; ++a) i[a] = r % im.dims[a], r /= im.dims[a];
    const Label l = im.at(i);
    bool diff = false;
    for (int a = 0; a < D; ++a)
      for (int s : {-1, 1}) {
        IVec<D> n = i;
        n[a] += s;
        diff = diff || im.at_or(n, bg) != l;
      }
    b += diff;
  }
  return b;
}

}  // namespace

TEST(MemoryEstimate, CountsMatchBruteForce) {
  for (const char* name : {"nested", "voronoi", "pinches"}) {
    auto any = make_phantom(name, 20);
    ASSERT_TRUE(any.ok()) << any.error();
    const Image3& im = std::get<Image3>(*any);
    const MemoryEstimate e = estimate_mesh_memory(im, MeshOptions{});
    EXPECT_EQ(e.voxels, im.size()) << name;
    EXPECT_EQ(e.boundary_voxels, brute_boundary(im, 0)) << name;
    EXPECT_EQ(e.labels, static_cast<std::int64_t>(count_labels(im).size())) << name;
    EXPECT_GT(e.bytes, 0);
  }
  auto any = make_phantom("letters", 40);
  ASSERT_TRUE(any.ok());
  const Image2& im2 = std::get<Image2>(*any);
  const MemoryEstimate e2 = estimate_mesh_memory(im2, MeshOptions{});
  EXPECT_EQ(e2.voxels, im2.size());
  EXPECT_EQ(e2.boundary_voxels, brute_boundary(im2, 0));
}

TEST(MemoryEstimate, AnisotropicImagesCountTheIsotropicGrid) {
  auto any = make_phantom("ball", 16);
  ASSERT_TRUE(any.ok());
  Image3 im = std::get<Image3>(*any);
  const MemoryEstimate iso = estimate_mesh_memory(im, MeshOptions{});
  im.frame.spacing = {1, 1, 3};  // each native voxel is three iso cells along z
  const MemoryEstimate aniso = estimate_mesh_memory(im, MeshOptions{});
  EXPECT_EQ(aniso.voxels, 3 * iso.voxels);
  EXPECT_GT(aniso.boundary_voxels, iso.boundary_voxels);
  EXPECT_GT(aniso.bytes, iso.bytes);
}

TEST(MemoryEstimate, GrowsWithTheImage) {
  std::int64_t last = 0;
  for (int n : {16, 32, 64}) {
    auto any = make_phantom("voronoi", n);
    ASSERT_TRUE(any.ok());
    const auto e = estimate_mesh_memory(std::get<Image3>(*any), MeshOptions{});
    EXPECT_GT(e.bytes, last) << n;
    last = e.bytes;
  }
}

TEST(MemoryEstimate, MemAvailableParsing) {
  EXPECT_EQ(parse_mem_available("MemTotal:       24000000 kB\nMemFree:  100 kB\nMemAvailable:   19876543 kB\n"),
            std::int64_t(19876543) * 1024);
  EXPECT_FALSE(parse_mem_available("MemTotal: 5 kB\n").has_value());
  EXPECT_FALSE(parse_mem_available("MemAvailable: lots\n").has_value());
  const auto here = available_memory_bytes();
  ASSERT_TRUE(here.has_value());  // Linux has /proc/meminfo
  EXPECT_GT(*here, 0);
}

TEST(MemoryEstimate, RefusalRule) {
  MemoryEstimate e;
  e.voxels = 1000;
  e.boundary_voxels = 100;
  e.labels = 3;
  e.bytes = 5'000'000'000;
  // Fits: more available than needed, no limit.
  EXPECT_FALSE(memory_refusal(e, std::int64_t(8'000'000'000), 0, 0).has_value());
  // What the process already holds counts as available to it.
  EXPECT_FALSE(memory_refusal(e, std::int64_t(4'000'000'000), 2'000'000'000, 0).has_value());
  // Not enough memory on the machine.
  const auto r = memory_refusal(e, std::int64_t(3'000'000'000), 1'000'000'000, 0);
  ASSERT_TRUE(r.has_value());
  EXPECT_NE(r->find("5.00 GB"), std::string::npos) << *r;
  EXPECT_NE(r->find("available"), std::string::npos) << *r;
  // A user limit below the estimate.
  const auto l = memory_refusal(e, std::int64_t(80'000'000'000), 0, 4'000'000'000);
  ASSERT_TRUE(l.has_value());
  EXPECT_NE(l->find("--max-memory"), std::string::npos) << *l;
  // Unknown availability: only the user limit applies.
  EXPECT_FALSE(memory_refusal(e, std::nullopt, 0, 0).has_value());
}

TEST(MemoryGuard, CliRefusesWithExitTwoAndNoOutput) {
  const auto img = test::tmp_path("nested.nii.gz");
  auto r = test::run(test::kCli, "phantom nested --size 16 -o " + img);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto out = test::tmp_path("out.vtu");
  std::filesystem::remove(out);  // from an earlier run
  r = test::run(test::kCli, "mesh " + img + " -o " + out + " -q --max-memory 0.001");
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("hord: " + img + ": meshing needs an estimated", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("--max-memory"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  // A limit above the estimate lets it through, and the report carries the estimate.
  r = test::run(test::kCli, "mesh " + img + " -o " + out + " -q --max-memory 100 --report " + test::tmp_path("r.json"));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(out));
  EXPECT_NE(r.out.find("memory estimate:"), std::string::npos) << r.out;
}

// The guard is only as good as its bound: on phantoms the estimate the CLI
// prints stays above the peak it measures (Release build; sanitizers' shadow
// memory is not in the model).
TEST(MemoryEstimate, BoundsTheMeasuredPeak) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer's shadow memory is outside the model";
#else
  for (const auto& [name, size] : {std::pair{"voronoi", 40}, std::pair{"torus", 48}, std::pair{"pinches", 32}}) {
    const auto img = test::tmp_path(std::string(name) + "_guard.nii.gz");
    auto r = test::run(test::kCli, "phantom " + std::string(name) + " --size " + std::to_string(size) + " -o " + img);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto report = test::tmp_path(std::string(name) + "_guard.json");
    r = test::run(test::kCli, "mesh " + img + " -o " + test::tmp_path("guard.vtu") + " -q --report " + report);
    ASSERT_EQ(r.code, 0) << r.err;
    std::ifstream in(report);
    const auto j = nlohmann::json::parse(in);
    const double peak = j.at("peak_rss_kb").get<double>() * 1024.0;
    const double estimate = j.at("memory_estimate").at("bytes").get<double>();
    EXPECT_GE(estimate, peak) << name;
    EXPECT_LE(estimate, 4 * peak) << name;  // and not so far above that it refuses what would fit
  }
#endif
}

// Each worker beyond the first costs memory: the estimate counts the threads
// allowed (--threads sets the same tbb limit).
TEST(MemoryEstimate, CountsTheAllowedThreads) {
  auto any = make_phantom("voronoi", 24);
  ASSERT_TRUE(any.ok());
  const Image3& im = std::get<Image3>(*any);
  MemoryEstimate one, four;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = estimate_mesh_memory(im, MeshOptions{});
  }
  const MemoryModel m{1e6, 1.0, 100.0, 1.0, 2.0, 50.0};
  MemoryEstimate mine;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 4);
    four = estimate_mesh_memory(im, MeshOptions{});
    mine = estimate_mesh_memory(im, MeshOptions{}, m);
  }
  EXPECT_EQ(one.threads, 1);
  EXPECT_EQ(one.voxels, four.voxels);
  EXPECT_EQ(one.boundary_voxels, four.boundary_voxels);
  if (four.threads > 1) {
    EXPECT_GT(four.bytes, one.bytes);
  }
  // The model's formula, term by term.
  const double n = static_cast<double>(mine.voxels), b = static_cast<double>(mine.boundary_voxels);
  const double t = static_cast<double>(mine.threads - 1);
  EXPECT_NEAR(static_cast<double>(mine.bytes), 1e6 + n + 100 * b + t * (2 * n + 50 * b), 1.0);
}
