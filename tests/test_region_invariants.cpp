// region_invariants (runs, stretches of lattice rows) against the plain
// count: components by a search over the 3^D - 1 neighbours of each voxel,
// χ by visiting every lattice cell and adding (-1)^dim once per distinct
// component among the voxels around it. Random images with long runs and
// speckle, pinches at edges and corners, labels on the grid's sides; 2D and
// 3D; 1 and 2 threads.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <map>
#include <random>

#include "check/region_invariants.hpp"

using namespace hord;
using namespace hord::detail;

namespace {

template <int D>
std::vector<MaterialTopology> plain(const std::vector<Label>& lab, const IVec<D>& dims, Label background) {
  std::int64_t n = 1;
  for (auto d : dims) n *= d;
  auto index = [&](const IVec<D>& i) -> std::int64_t {
    std::int64_t k = 0;
    for (int a = D - 1; a >= 0; --a) {
      if (i[a] < 0 || i[a] >= dims[a]) return -1;
      k = k * dims[a] + i[a];
    }
    return k;
  };
  auto coords = [&](std::int64_t k) {
    IVec<D> i{};
    for (int a = 0; a < D; ++a) i[a] = k % dims[a], k /= dims[a];
    return i;
  };
  int around = 1;
  for (int a = 0; a < D; ++a) around *= 3;
  std::vector<std::int32_t> comp(static_cast<std::size_t>(n), -1);
  std::vector<Label> comp_label;
  for (std::int64_t k = 0; k < n; ++k) {
    if (lab[static_cast<std::size_t>(k)] == background || comp[static_cast<std::size_t>(k)] >= 0) continue;
    const auto id = static_cast<std::int32_t>(comp_label.size());
    comp_label.push_back(lab[static_cast<std::size_t>(k)]);
    std::vector<std::int64_t> stack{k};
    comp[static_cast<std::size_t>(k)] = id;
    while (!stack.empty()) {
      const auto i = coords(stack.back());
      stack.pop_back();
      for (int o = 0; o < around; ++o) {
        IVec<D> j = i;
        int t = o;
        for (int a = 0; a < D; ++a) j[a] += t % 3 - 1, t /= 3;
        const auto kj = index(j);
        if (kj < 0 || comp[static_cast<std::size_t>(kj)] >= 0 || lab[static_cast<std::size_t>(kj)] != comp_label[static_cast<std::size_t>(id)]) continue;
        comp[static_cast<std::size_t>(kj)] = id;
        stack.push_back(kj);
      }
    }
  }
  std::vector<std::int64_t> chi(comp_label.size(), 0);
  IVec<D> pd{};
  std::int64_t np = 1;
  for (int a = 0; a < D; ++a) pd[a] = dims[a] + 1, np *= pd[a];
  for (std::int64_t q = 0; q < np; ++q) {
    IVec<D> p{};
    std::int64_t t = q;
    for (int a = 0; a < D; ++a) p[a] = t % pd[a], t /= pd[a];
    for (int S = 0; S < (1 << D); ++S) {  // the cell at p spanning the axes in S
      bool valid = true;
      for (int a = 0; a < D; ++a)
        if ((S >> a & 1) && p[a] >= dims[a]) valid = false;
      if (!valid) continue;
      std::vector<std::int32_t> seen;
      for (int c = 0; c < (1 << D); ++c) {  // voxels p - 1 + c along the axes not in S, p along those in S
        if ((c & S) != S) continue;
        IVec<D> v = p;
        for (int a = 0; a < D; ++a) v[a] = p[a] - 1 + (c >> a & 1);
        const auto k = index(v);
        if (k >= 0 && comp[static_cast<std::size_t>(k)] >= 0) seen.push_back(comp[static_cast<std::size_t>(k)]);
      }
      std::sort(seen.begin(), seen.end());
      seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
      for (auto x : seen) chi[static_cast<std::size_t>(x)] += __builtin_popcount(static_cast<unsigned>(S)) & 1 ? -1 : 1;
    }
  }
  std::map<Label, MaterialTopology> by_label;
  for (std::int64_t k = 0; k < n; ++k)
    if (lab[static_cast<std::size_t>(k)] != background) {
      auto& m = by_label[lab[static_cast<std::size_t>(k)]];
      m.label = lab[static_cast<std::size_t>(k)];
      ++m.cells;
    }
  for (std::size_t c = 0; c < chi.size(); ++c) by_label[comp_label[c]].region.euler.push_back(chi[c]);
  std::vector<MaterialTopology> out;
  for (auto& [l, m] : by_label) {
    std::sort(m.region.euler.begin(), m.region.euler.end());
    out.push_back(m);
  }
  return out;
}

template <int D>
void random_images(std::uint32_t seed, int trials) {
  std::mt19937 rng(seed);
  int nontrivial = 0;
  for (int trial = 0; trial < trials; ++trial) {
    IVec<D> dims{};
    std::int64_t n = 1;
    for (int a = 0; a < D; ++a) dims[a] = 1 + static_cast<std::int64_t>(rng() % (D == 3 ? 10 : 24)), n *= dims[a];
    std::vector<Label> lab(static_cast<std::size_t>(n), 0);
    // Runs of random length and label (long runs, gaps, speckle).
    const auto labels = 1 + static_cast<unsigned>(rng() % 3), fill = 2 + static_cast<unsigned>(rng() % 4);
    for (std::int64_t k = 0; k < n;) {
      const std::int64_t len = 1 + static_cast<std::int64_t>(rng() % (trial % 2 ? 8 : 2));
      const Label l = rng() % fill == 0 ? Label(0) : static_cast<Label>(1 + rng() % labels);
      for (std::int64_t j = 0; j < len && k < n; ++j) lab[static_cast<std::size_t>(k++)] = l;
    }
    const Label background = trial % 7 == 3 ? Label(1) : Label(0);
    const auto want = plain<D>(lab, dims, background);
    for (const auto& m : want) nontrivial += m.region.components() > 1 || (m.region.components() == 1 && m.region.euler[0] != 1);
    auto same = [&](const std::vector<MaterialTopology>& got) {
      if (got.size() != want.size()) return false;
      for (std::size_t i = 0; i < got.size(); ++i)
        if (got[i].label != want[i].label || got[i].cells != want[i].cells || !(got[i].region == want[i].region)) return false;
      return true;
    };
    ASSERT_TRUE(same(region_invariants<D>(lab, dims, background))) << "trial " << trial;
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    ASSERT_TRUE(same(region_invariants<D>(lab, dims, background))) << "one thread, trial " << trial;
  }
  EXPECT_GT(nontrivial, trials / 2);  // tunnels, cavities, several components
}

}  // namespace

TEST(RegionInvariants, LabelImagesAtRandomCountLikeTheLatticeCellsIn3D) { random_images<3>(11, 300); }
TEST(RegionInvariants, LabelImagesAtRandomCountLikeTheLatticeCellsIn2D) { random_images<2>(12, 600); }

// Two cubes meeting at one corner: one component (closed cubes), χ 1; a
// ring of voxels around a hole: χ 0; two long runs touching diagonally at
// their ends only.
TEST(RegionInvariants, PinchesAndRings) {
  {
    const IVec<3> d{2, 2, 2};
    std::vector<Label> lab(8, 0);
    lab[0] = lab[7] = 5;
    const auto r = region_invariants<3>(lab, d, 0);
    ASSERT_EQ(r.size(), 1u);
    EXPECT_EQ(r[0].region.euler, std::vector<std::int64_t>{1});
  }
  {
    const IVec<2> d{3, 3};
    std::vector<Label> lab(9, 2);
    lab[4] = 0;
    EXPECT_EQ(region_invariants<2>(lab, d, 0)[0].region.euler, std::vector<std::int64_t>{0});
  }
  {
    const IVec<2> d{12, 2};
    std::vector<Label> lab(24, 0);
    for (int x = 0; x < 6; ++x) lab[static_cast<std::size_t>(x)] = 3;        // row 0: [0, 6)
    for (int x = 6; x < 12; ++x) lab[static_cast<std::size_t>(12 + x)] = 3;  // row 1: [6, 12)
    EXPECT_EQ(region_invariants<2>(lab, d, 0)[0].region.euler, std::vector<std::int64_t>{1});
    lab[12 + 6] = 0;  // now they miss each other
    EXPECT_EQ(region_invariants<2>(lab, d, 0)[0].region.euler, (std::vector<std::int64_t>{1, 1}));
  }
}
