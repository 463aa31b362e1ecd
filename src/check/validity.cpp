#include "check/validity.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <mutex>
#include <limits>

#include "geometry/bvh.hpp"
#include "geometry/intersect.hpp"
#include "geometry/predicates.hpp"

namespace hord::detail {

namespace {

template <int D>
using IP = std::array<std::int64_t, D>;

// Orientation of a cell in u-space: exact on integer coordinates when the mesh
// is on the lattice, filtered floating point otherwise (0 = not distinguishable
// from zero).
template <int D>
int orientation(const MeshGeometry<D>& g, const std::array<std::int32_t, D + 1>& c, double* volume) {
  const auto& u = g.u;
  auto at = [&](int k) { return u[static_cast<std::size_t>(c[k])]; };
  auto iat = [&](int k) { return g.iu[static_cast<std::size_t>(c[k])]; };
  double det = 0;
  int s;
  if constexpr (D == 3) {
    s = g.lattice ? geom::orient3d(iat(0), iat(1), iat(2), iat(3)) : geom::orient3d_filtered(at(0), at(1), at(2), at(3), &det);
    if (g.lattice) geom::orient3d_filtered(at(0), at(1), at(2), at(3), &det);
    *volume = det / 6.0;
  } else {
    s = g.lattice ? geom::orient2d(iat(0), iat(1), iat(2)) : geom::orient2d_filtered(at(0), at(1), at(2), &det);
    if (g.lattice) geom::orient2d_filtered(at(0), at(1), at(2), &det);
    *volume = det / 2.0;
  }
  return s;
}

// Side of apex relative to the facet (D points) plane/line, exact on iu.
template <int D>
int side(const MeshGeometry<D>& g, const std::array<std::int32_t, D>& f, std::int32_t apex) {
  auto iat = [&](std::int32_t v) { return g.iu[static_cast<std::size_t>(v)]; };
  if constexpr (D == 3)
    return geom::orient3d(iat(f[0]), iat(f[1]), iat(f[2]), iat(apex));
  else
    return geom::orient2d(iat(f[0]), iat(f[1]), iat(apex));
}

// Strictly inside the cell, by orientation signs (double; q is not a lattice point).
template <int D>
bool strictly_inside(const std::vector<Vec<D>>& u, const std::array<std::int32_t, D + 1>& c, const Vec<D>& q) {
  std::array<Vec<D>, D + 1> v;
  for (int k = 0; k <= D; ++k) v[k] = u[static_cast<std::size_t>(c[k])];
  double dets[D + 1];
  double full;
  if constexpr (D == 3) {
    geom::orient3d_filtered(v[0], v[1], v[2], v[3], &full);
    geom::orient3d_filtered(q, v[1], v[2], v[3], &dets[0]);
    geom::orient3d_filtered(v[0], q, v[2], v[3], &dets[1]);
    geom::orient3d_filtered(v[0], v[1], q, v[3], &dets[2]);
    geom::orient3d_filtered(v[0], v[1], v[2], q, &dets[3]);
  } else {
    geom::orient2d_filtered(v[0], v[1], v[2], &full);
    geom::orient2d_filtered(q, v[1], v[2], &dets[0]);
    geom::orient2d_filtered(v[0], q, v[2], &dets[1]);
    geom::orient2d_filtered(v[0], v[1], q, &dets[2]);
  }
  if (full == 0) return false;
  const double margin = 1e-9 * std::abs(full);
  for (int k = 0; k <= D; ++k)
    if (dets[k] * (full > 0 ? 1 : -1) <= margin) return false;
  return true;
}

// Points bucketed on a uniform grid with an occupancy bitmap, to find the
// points inside many small boxes quickly.
template <int D>
class PointGrid {
 public:
  PointGrid(const std::vector<Vec<D>>& pts, const std::vector<char>& valid) {
    lo_.fill(std::numeric_limits<double>::infinity());
    Vec<D> hi;
    hi.fill(-std::numeric_limits<double>::infinity());
    std::size_t count = 0;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (valid[i]) {
        ++count;
        for (int a = 0; a < D; ++a) lo_[a] = std::min(lo_[a], pts[i][a]), hi[a] = std::max(hi[a], pts[i][a]);
      }
    if (!count) return;
    double vol = 1;
    for (int a = 0; a < D; ++a) vol *= std::max(hi[a] - lo_[a], 1e-9);
    h_ = std::max(std::pow(vol / static_cast<double>(std::max<std::size_t>(count, 1 << 16)), 1.0 / D), 1e-9);
    total_ = 1;
    for (int a = 0; a < D; ++a) {
      dims_[a] = static_cast<std::int64_t>((hi[a] - lo_[a]) / h_) + 1;
      total_ *= dims_[a];
    }
    occupied_.assign(static_cast<std::size_t>(total_ / 64 + 1), 0);
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (valid[i]) {
        const auto k = key(cell_of(pts[i]));
        occupied_[static_cast<std::size_t>(k / 64)] |= std::uint64_t(1) << (k % 64);
        entries_.emplace_back(k, static_cast<std::int32_t>(i));
      }
    std::sort(entries_.begin(), entries_.end());
  }

  template <class F>
  void in_box(const Vec<D>& lo, const Vec<D>& hi, F&& f) const {
    if (entries_.empty()) return;
    IVec<D> a0{}, a1{};
    for (int a = 0; a < D; ++a) {
      a0[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor((lo[a] - lo_[a]) / h_)));
      a1[a] = std::min<std::int64_t>(dims_[a] - 1, static_cast<std::int64_t>(std::floor((hi[a] - lo_[a]) / h_)));
      if (a1[a] < a0[a]) return;
    }
    IVec<D> c = a0;
    while (true) {
      const auto k = key(c);
      if (occupied_[static_cast<std::size_t>(k / 64)] >> (k % 64) & 1) {
        auto it = std::lower_bound(entries_.begin(), entries_.end(), std::make_pair(k, std::int32_t(-1)));
        for (; it != entries_.end() && it->first == k; ++it) f(it->second);
      }
      int a = 0;
      for (; a < D; ++a) {
        if (++c[a] <= a1[a]) break;
        c[a] = a0[a];
      }
      if (a == D) break;
    }
  }

 private:
  IVec<D> cell_of(const Vec<D>& p) const {
    IVec<D> c{};
    for (int a = 0; a < D; ++a)
      c[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((p[a] - lo_[a]) / h_)), 0, dims_[a] - 1);
    return c;
  }
  std::int64_t key(const IVec<D>& c) const {
    std::int64_t k = c[D - 1];
    for (int a = D - 2; a >= 0; --a) k = k * dims_[a] + c[a];
    return k;
  }
  Vec<D> lo_{};
  double h_ = 1;
  IVec<D> dims_{};
  std::int64_t total_ = 0;
  std::vector<std::uint64_t> occupied_;
  std::vector<std::pair<std::int64_t, std::int32_t>> entries_;
};

}  // namespace

template <int D>
ValidityReport mesh_validity(const MeshGeometry<D>& g, std::int32_t background, double unit_volume) {
  const Mesh<D>& mesh = *g.mesh;
  ValidityReport r;
  r.points = static_cast<std::int64_t>(mesh.points.size());
  r.cells = static_cast<std::int64_t>(mesh.cells.size());
  r.lattice = g.lattice;
  const std::size_t n = mesh.cells.size();
  std::mutex ex_mutex;
  auto example = [&](const std::string& s) {
    std::lock_guard<std::mutex> lock(ex_mutex);
    if (r.examples.size() < 12) r.examples.push_back(s);
  };

  for (std::size_t v = 0; v < mesh.points.size(); ++v)
    if (g.incidence.offsets[v + 1] == g.incidence.offsets[v]) ++r.unused_points;

  // Orientation, volumes.
  std::vector<signed char> orient(n, 0);
  std::atomic<std::int64_t> inverted{0}, degenerate{0}, repeated{0};
  // Each cell's volume (-1: not measured), summed per label in cell order
  // below: the same report whatever the scheduling.
  std::vector<double> cell_volume(n, -1.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
    for (std::size_t c = range.begin(); c != range.end(); ++c) {
      const auto& cell = mesh.cells[c];
      bool rep = false;
      for (int i = 0; i <= D; ++i)
        for (int j = i + 1; j <= D; ++j) rep |= cell[i] == cell[j];
      if (rep) {
        ++repeated;
        example(fmt::format("cell {} uses a point twice", c));
        continue;
      }
      double volume = 0;
      const int s = orientation<D>(g, cell, &volume) * g.handedness;
      orient[c] = static_cast<signed char>(s);
      if (s < 0) {
        ++inverted;
        example(fmt::format("cell {} is inverted", c));
      } else if (s == 0) {
        ++degenerate;
        example(fmt::format("cell {} is degenerate (zero volume)", c));
      }
      cell_volume[c] = std::abs(volume) * unit_volume;
    }
  });
  r.inverted = inverted, r.degenerate = degenerate, r.repeated_vertex = repeated;
  std::map<std::int32_t, double> volumes;
  for (std::size_t c = 0; c < n; ++c)
    if (cell_volume[c] >= 0) volumes[mesh.labels[c]] += cell_volume[c];
  for (const auto& [l, v] : volumes)
    if (l != background) r.volumes.push_back({l, v, 0.0});

  // Duplicate cells: same vertex set.
  {
    std::vector<std::pair<std::array<std::int32_t, D + 1>, std::int32_t>> keys(n);
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t c) {
      auto k = mesh.cells[c];
      std::sort(k.begin(), k.end());
      keys[c] = {k, static_cast<std::int32_t>(c)};
    });
    tbb::parallel_sort(keys.begin(), keys.end());
    for (std::size_t i = 1; i < n; ++i)
      if (keys[i].first == keys[i - 1].first) {
        ++r.duplicate_cells;
        example(fmt::format("cell {} duplicates cell {}", keys[i].second, keys[i - 1].second));
      }
  }

  // Facet sharing and folds.
  std::vector<std::pair<std::int32_t, int>> open;  // (cell, facet) used once
  for (std::size_t c = 0; c < n; ++c) {
    for (int f = 0; f <= D; ++f) {
      const std::int32_t nb = g.neighbors[c * (D + 1) + f];
      if (nb == kNonManifold) {
        ++r.nonmanifold_facets;
        example(fmt::format("facet {} of cell {} is shared by three or more cells", f, c));
      } else if (nb == kNoNeighbor) {
        bool rep = false;
        for (int i = 0; i <= D; ++i)
          for (int j = i + 1; j <= D; ++j) rep |= mesh.cells[c][i] == mesh.cells[c][j];
        if (!rep) open.emplace_back(static_cast<std::int32_t>(c), f);
      } else if (static_cast<std::size_t>(nb) > c) {
        std::array<std::int32_t, D> fv{};
        for (int k = 0; k < D; ++k) fv[k] = mesh.cells[c][kOutwardFacets<D>[f][k]];
        const auto& other = mesh.cells[static_cast<std::size_t>(nb)];
        std::int32_t apex_o = -1;
        for (auto v : other)
          if (std::find(fv.begin(), fv.end(), v) == fv.end()) apex_o = v;
        const int s1 = side<D>(g, fv, mesh.cells[c][f]), s2 = side<D>(g, fv, apex_o);
        if (s1 != 0 && s1 == s2) {
          ++r.folded_facets;
          example(fmt::format("cells {} and {} lie on the same side of their shared facet", c, nb));
        }
      }
    }
  }
  r.boundary_facets = static_cast<std::int64_t>(open.size());

  // Cracks: the outside of a boundary facet must be unmeshed. A point just
  // outside the centre of every boundary facet is tested against every cell
  // whose box contains it (found through a grid over the points).
  if (!open.empty()) {
    std::vector<Vec<D>> q(open.size());
    std::vector<char> valid_q(open.size(), 0);
    tbb::parallel_for(std::size_t(0), open.size(), [&](std::size_t i) {
      const auto [c, f] = open[i];
      const auto& cell = mesh.cells[static_cast<std::size_t>(c)];
      std::array<Vec<D>, D> fv;
      for (int k = 0; k < D; ++k) fv[k] = g.u[static_cast<std::size_t>(cell[kOutwardFacets<D>[f][k]])];
      Vec<D> m{}, nrm{};
      for (const auto& v : fv)
        for (int a = 0; a < D; ++a) m[a] += v[a] / D;
      double size = 0;
      if constexpr (D == 3) {
        const auto e1 = geom::sub<3>(fv[1], fv[0]), e2 = geom::sub<3>(fv[2], fv[0]);
        nrm = geom::cross(e1, e2);
        const double area2 = std::sqrt(geom::dot<3>(nrm, nrm));
        const double perim = std::sqrt(geom::dot<3>(e1, e1)) + std::sqrt(geom::dot<3>(e2, e2)) +
                             std::sqrt(geom::dist2<3>(fv[1], fv[2]));
        if (area2 == 0 || perim == 0) return;
        size = area2 / perim;  // the inradius
        for (auto& x : nrm) x /= area2;
      } else {
        const auto e = geom::sub<2>(fv[1], fv[0]);
        const double len = std::sqrt(geom::dot<2>(e, e));
        if (len == 0) return;
        nrm = {e[1] / len, -e[0] / len};
        size = len;
      }
      // Outward for a cell positive in u-space.
      const double sgn = orient[static_cast<std::size_t>(c)] * g.handedness < 0 ? -1.0 : 1.0;
      for (int a = 0; a < D; ++a) q[i][a] = m[a] + sgn * 1e-3 * size * nrm[a];
      valid_q[i] = 1;
    });
    const PointGrid<D> grid(q, valid_q);
    std::vector<char> hit(open.size(), 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
      for (std::size_t c = range.begin(); c != range.end(); ++c) {
        const auto& cell = mesh.cells[c];
        Vec<D> lo = g.u[static_cast<std::size_t>(cell[0])], hi = lo;
        for (auto v : cell)
          for (int a = 0; a < D; ++a) {
            lo[a] = std::min(lo[a], g.u[static_cast<std::size_t>(v)][a]);
            hi[a] = std::max(hi[a], g.u[static_cast<std::size_t>(v)][a]);
          }
        grid.in_box(lo, hi, [&](std::int32_t i) {
          std::atomic_ref<char> h(hit[static_cast<std::size_t>(i)]);
          if (open[static_cast<std::size_t>(i)].first == static_cast<std::int32_t>(c) || h.load(std::memory_order_relaxed)) return;
          if (strictly_inside<D>(g.u, cell, q[static_cast<std::size_t>(i)])) h.store(1, std::memory_order_relaxed);
        });
      }
    });
    for (std::size_t i = 0; i < open.size(); ++i)
      if (hit[i]) {
        ++r.cracks;
        example(fmt::format("facet {} of cell {} is on the boundary but its outside is meshed (crack or overlap)",
                            open[i].second, open[i].first));
      }
  }

  // Boundary facets that intersect without sharing a point.
  if (open.size() > 1) {
    std::vector<std::array<std::int32_t, D>> fv(open.size());
    std::vector<geom::P<D>> lo(open.size()), hi(open.size());
    for (std::size_t i = 0; i < open.size(); ++i) {
      const auto& cell = mesh.cells[static_cast<std::size_t>(open[i].first)];
      for (int k = 0; k < D; ++k) fv[i][k] = cell[kOutwardFacets<D>[open[i].second][k]];
      lo[i] = hi[i] = g.u[static_cast<std::size_t>(fv[i][0])];
      for (auto v : fv[i])
        for (int a = 0; a < D; ++a) {
          lo[i][a] = std::min(lo[i][a], g.u[static_cast<std::size_t>(v)][a]);
          hi[i][a] = std::max(hi[i][a], g.u[static_cast<std::size_t>(v)][a]);
        }
    }
    geom::Bvh<D> bvh;
    bvh.build(lo, hi);
    std::atomic<std::int64_t> hits{0};
    tbb::parallel_for(std::size_t(0), open.size(), [&](std::size_t i) {
      bvh.overlapping(lo[i], hi[i], [&](std::int32_t j) {
        if (static_cast<std::size_t>(j) <= i) return;
        for (auto a : fv[i])
          for (auto b : fv[static_cast<std::size_t>(j)])
            if (a == b) return;  // adjacent facets: their contact is their shared point
        bool x;
        if constexpr (D == 3) {
          std::array<geom::I3, 3> t, s;
          for (int k = 0; k < 3; ++k) {
            t[k] = g.iu[static_cast<std::size_t>(fv[i][k])];
            s[k] = g.iu[static_cast<std::size_t>(fv[static_cast<std::size_t>(j)][k])];
          }
          x = geom::triangles_intersect(t, s);
        } else {
          std::array<geom::I2, 2> t, s;
          for (int k = 0; k < 2; ++k) {
            t[k] = g.iu[static_cast<std::size_t>(fv[i][k])];
            s[k] = g.iu[static_cast<std::size_t>(fv[static_cast<std::size_t>(j)][k])];
          }
          x = geom::segments_intersect(t, s);
        }
        if (x) {
          ++hits;
          example(fmt::format("boundary facets of cells {} and {} intersect", open[i].first, open[static_cast<std::size_t>(j)].first));
        }
      });
    });
    r.boundary_intersections = hits;
  }
  std::sort(r.examples.begin(), r.examples.end());
  return r;
}

template ValidityReport mesh_validity(const MeshGeometry<2>&, std::int32_t, double);
template ValidityReport mesh_validity(const MeshGeometry<3>&, std::int32_t, double);

}  // namespace hord::detail
