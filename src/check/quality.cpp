#include "check/quality.hpp"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <numbers>

#include "geometry/distance.hpp"
#include "hord/mesh_adjacency.hpp"

namespace hord::detail {

namespace {
constexpr double kDeg = 180.0 / std::numbers::pi;
constexpr int kFine = 1800;  // 0.1° bins for percentiles
const double kThresholds[] = {5.0, 10.0, 15.0, 19.47, 30.0};

struct Acc {
  std::vector<std::int64_t> fine = std::vector<std::int64_t>(kFine, 0);
  double mn = 180, mx = 0;
  std::int64_t angles = 0;
  std::array<std::int64_t, 5> below{};
};
}  // namespace

std::array<double, 6> dihedral_angles(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c, const Vec<3>& d) {
  const std::array<Vec<3>, 4> v{a, b, c, d};
  std::array<Vec<3>, 4> n;  // normal of the facet opposite vertex k, outward for a positive cell
  for (int k = 0; k < 4; ++k) {
    const auto& f = kOutwardFacets<3>[k];
    n[k] = geom::cross(geom::sub<3>(v[f[1]], v[f[0]]), geom::sub<3>(v[f[2]], v[f[0]]));
  }
  // The dihedral angle at edge (i, j) is between the facets opposite the other two vertices.
  std::array<double, 6> out{};
  int e = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      int k = -1, l = -1;
      for (int m = 0; m < 4; ++m)
        if (m != i && m != j) (k < 0 ? k : l) = m;
      const auto x = geom::cross(n[k], n[l]);
      out[e++] = std::atan2(std::sqrt(geom::dot<3>(x, x)), -geom::dot<3>(n[k], n[l])) * kDeg;
    }
  return out;
}

std::array<double, 3> triangle_angles(const Vec<2>& a, const Vec<2>& b, const Vec<2>& c) {
  const std::array<Vec<2>, 3> v{a, b, c};
  std::array<double, 3> out{};
  for (int i = 0; i < 3; ++i) {
    const auto u = geom::sub<2>(v[(i + 1) % 3], v[i]), w = geom::sub<2>(v[(i + 2) % 3], v[i]);
    out[i] = std::atan2(std::abs(u[0] * w[1] - u[1] * w[0]), geom::dot<2>(u, w)) * kDeg;
  }
  return out;
}

template <int D>
QualityReport mesh_quality(const Mesh<D>& mesh) {
  tbb::combinable<Acc> acc;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.cells.size(), 4096), [&](const auto& r) {
    auto& a = acc.local();
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      const auto& cell = mesh.cells[c];
      bool rep = false;
      for (int i = 0; i <= D; ++i)
        for (int j = i + 1; j <= D; ++j) rep |= cell[i] == cell[j];
      if (rep) continue;
      auto p = [&](int k) { return mesh.points[static_cast<std::size_t>(cell[k])]; };
      double cell_min = 180;
      auto add = [&](double ang) {
        a.fine[static_cast<std::size_t>(std::clamp(static_cast<int>(ang * 10), 0, kFine - 1))]++;
        a.mn = std::min(a.mn, ang);
        a.mx = std::max(a.mx, ang);
        cell_min = std::min(cell_min, ang);
        ++a.angles;
      };
      if constexpr (D == 3) {
        for (double ang : dihedral_angles(p(0), p(1), p(2), p(3))) add(ang);
      } else {
        for (double ang : triangle_angles(p(0), p(1), p(2))) add(ang);
      }
      for (std::size_t t = 0; t < std::size(kThresholds); ++t)
        if (cell_min < kThresholds[t]) ++a.below[t];
    }
  });
  Acc all;
  acc.combine_each([&](const Acc& a) {
    for (int i = 0; i < kFine; ++i) all.fine[static_cast<std::size_t>(i)] += a.fine[static_cast<std::size_t>(i)];
    all.mn = std::min(all.mn, a.mn);
    all.mx = std::max(all.mx, a.mx);
    all.angles += a.angles;
    for (std::size_t t = 0; t < all.below.size(); ++t) all.below[t] += a.below[t];
  });
  QualityReport q;
  q.dihedral = D == 3;
  q.angles = all.angles;
  q.min_angle = all.angles ? all.mn : 0;
  q.max_angle = all.angles ? all.mx : 0;
  q.histogram.assign(180, 0);
  for (int i = 0; i < kFine; ++i) q.histogram[static_cast<std::size_t>(i / 10)] += all.fine[static_cast<std::size_t>(i)];
  for (double pct : {1.0, 5.0, 25.0, 50.0, 75.0, 95.0, 99.0}) {
    if (!all.angles) break;
    const auto target = static_cast<std::int64_t>(std::ceil(pct / 100.0 * static_cast<double>(all.angles)));
    std::int64_t run = 0;
    int bin = 0;
    for (; bin < kFine; ++bin) {
      run += all.fine[static_cast<std::size_t>(bin)];
      if (run >= target) break;
    }
    // Upper edge of the bin holding the percentile, clamped to the exact extremes.
    q.percentiles.emplace_back(pct, std::clamp((bin + 1) / 10.0, q.min_angle, q.max_angle));
  }
  for (std::size_t t = 0; t < std::size(kThresholds); ++t) q.cells_below.emplace_back(kThresholds[t], all.below[t]);
  return q;
}

template QualityReport mesh_quality(const Mesh<2>&);
template QualityReport mesh_quality(const Mesh<3>&);

}  // namespace hord::detail
