#include "check/region_invariants.hpp"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "check/boundary_elements.hpp"
#include "check/complex_invariants.hpp"

namespace hord::detail {

namespace {

struct Run {
  std::int32_t x0, x1;  // voxels [x0, x1) along axis 0
};

// The rows a row's voxels touch in the forward half of the neighbourhood
// (the other half sees them from there): offsets in coordinates 1..D-1.
template <int D>
std::vector<IVec<D>> forward_rows() {
  std::vector<IVec<D>> out;
  if constexpr (D == 2) {
    out.push_back({0, 1});
  } else {
    out.push_back({0, 1, 0});
    for (int dy = -1; dy <= 1; ++dy) out.push_back({0, dy, 1});
  }
  return out;
}

}  // namespace

template <int D>
std::vector<MaterialTopology> region_invariants(const std::vector<Label>& lab, const IVec<D>& dims, Label background) {
  const std::int64_t nx = dims[0];
  std::int64_t rows = 1;
  for (int a = 1; a < D; ++a) rows *= dims[a];
  if (nx >= std::numeric_limits<std::int32_t>::max()) throw std::length_error("region_invariants: rows too long");

  // Runs, row by row: counted, offset, filled (in parallel, in row order).
  std::vector<std::int64_t> first(static_cast<std::size_t>(rows) + 1, 0);
  auto scan_row = [&](std::int64_t r, auto&& emit) {
    const Label* l = lab.data() + r * nx;
    for (std::int64_t x = 0; x < nx;) {
      std::int64_t e = x + 1;
      while (e < nx && l[e] == l[x]) ++e;
      if (l[x] != background) emit(static_cast<std::int32_t>(x), static_cast<std::int32_t>(e), l[x]);
      x = e;
    }
  };
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, 256), [&](const auto& rr) {
    for (std::int64_t r = rr.begin(); r != rr.end(); ++r) {
      std::int64_t c = 0;
      scan_row(r, [&](std::int32_t, std::int32_t, Label) { ++c; });
      first[static_cast<std::size_t>(r) + 1] = c;
    }
  });
  for (std::int64_t r = 0; r < rows; ++r) first[static_cast<std::size_t>(r) + 1] += first[static_cast<std::size_t>(r)];
  const std::int64_t nruns = first.back();
  if (nruns >= std::numeric_limits<std::int32_t>::max()) throw std::length_error("region_invariants: too many runs");
  std::vector<Run> run(static_cast<std::size_t>(nruns));
  std::vector<Label> run_label(static_cast<std::size_t>(nruns));
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, 256), [&](const auto& rr) {
    for (std::int64_t r = rr.begin(); r != rr.end(); ++r) {
      auto k = static_cast<std::size_t>(first[static_cast<std::size_t>(r)]);
      scan_row(r, [&](std::int32_t x0, std::int32_t x1, Label l) { run[k] = {x0, x1}, run_label[k++] = l; });
    }
  });

  // Components: union-find over runs, the smallest run index (the first voxel
  // in linear order) rooting each set, whatever the order of the unions. Two
  // runs of one label in rows that touch are connected when their ranges
  // overlap or meet at a corner (b ends at or after a's start, starts at or
  // before a's end). Runs of one row never touch: a run is maximal.
  UnionFind uf(static_cast<std::size_t>(nruns));
  auto join_rows = [&](std::int64_t r, std::int64_t r2) {
    std::int64_t j = first[static_cast<std::size_t>(r2)];
    const std::int64_t je = first[static_cast<std::size_t>(r2) + 1];
    for (std::int64_t i = first[static_cast<std::size_t>(r)]; i < first[static_cast<std::size_t>(r) + 1]; ++i) {
      const Run a = run[static_cast<std::size_t>(i)];
      while (j < je && run[static_cast<std::size_t>(j)].x1 < a.x0) ++j;
      for (std::int64_t k = j; k < je && run[static_cast<std::size_t>(k)].x0 <= a.x1; ++k)
        if (run_label[static_cast<std::size_t>(k)] == run_label[static_cast<std::size_t>(i)])
          uf.unite(static_cast<std::int32_t>(i), static_cast<std::int32_t>(k));
    }
  };
  const auto offsets = forward_rows<D>();
  const std::int64_t layers = dims[D - 1], layer_rows = rows / std::max<std::int64_t>(1, layers);
  // Rows q with last coordinate in [z0, z1), joined with rows below z_end:
  // a slab's unions stay inside its runs, so slabs run in parallel.
  auto join_layers = [&](std::int64_t z0, std::int64_t z1, std::int64_t z_end, bool crossing_only) {
    IVec<D> q{};
    for (std::int64_t r = z0 * layer_rows; r < z1 * layer_rows; ++r) {
      std::int64_t t = r;
      for (int a = 1; a < D; ++a) q[a] = t % dims[a], t /= dims[a];
      for (const auto& o : offsets) {
        if (crossing_only && o[D - 1] == 0) continue;
        IVec<D> q2 = q;
        for (int a = 1; a < D; ++a) q2[a] += o[a];
        if (q2[D - 1] >= z_end) continue;
        const std::int64_t r2 = voxel_row<D>(q2, dims);
        if (r2 >= 0) join_rows(r, r2);
      }
    }
  };
  const std::int64_t slabs = std::min<std::int64_t>(layers, 32);
  auto slab_begin = [&](std::int64_t s) { return layers * s / slabs; };
  tbb::parallel_for(std::int64_t(0), slabs, [&](std::int64_t s) { join_layers(slab_begin(s), slab_begin(s + 1), slab_begin(s + 1), false); });
  for (std::int64_t s = 1; s < slabs; ++s) {  // each slab's last layer with the next slab's first
    const std::int64_t z = slab_begin(s) - 1;
    join_layers(z, z + 1, z + 2, true);
  }
  // Compact component ids in index order of their roots.
  std::vector<std::int32_t> comp(static_cast<std::size_t>(nruns), -1);
  std::vector<Label> comp_label;
  for (std::int64_t i = 0; i < nruns; ++i)
    if (uf.parent[static_cast<std::size_t>(i)] == i) {
      comp[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(comp_label.size());
      comp_label.push_back(run_label[static_cast<std::size_t>(i)]);
    }
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nruns, 1 << 14), [&](const auto& rr) {
    for (std::int64_t i = rr.begin(); i != rr.end(); ++i) {
      std::int32_t x = static_cast<std::int32_t>(i);  // read-only find: no compression races
      while (uf.parent[static_cast<std::size_t>(x)] != x) x = uf.parent[static_cast<std::size_t>(x)];
      if (x != i) comp[static_cast<std::size_t>(i)] = comp[static_cast<std::size_t>(x)];
    }
  });
  uf.parent = {};
  const std::size_t ncomp = comp_label.size();

  // χ per component: every lattice cell of dimension k in the closure of a
  // component adds (-1)^k. A lattice cell is a point p and a set S of axes it
  // spans; its incident voxels vary in the axes not in S. Along a row of
  // lattice points (p[1..D-1] fixed) the voxels at x - 1 and x of the 2^(D-1)
  // voxel rows around decide the contributions, which change only where a
  // run starts or ends (at x0, x0 + 1, x1, x1 + 1) and at both ends: between
  // such events, one evaluation times the stretch's length.
  IVec<D> pdims{};
  for (int a = 0; a < D; ++a) pdims[a] = dims[a] + 1;
  std::int64_t point_rows = 1;
  for (int a = 1; a < D; ++a) point_rows *= pdims[a];
  constexpr int H = 1 << (D - 1);  // voxel rows around a lattice row
  tbb::combinable<std::vector<std::int64_t>> chi_local([&] { return std::vector<std::int64_t>(ncomp, 0); });
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, point_rows, 64), [&](const auto& rr) {
    auto& chi = chi_local.local();
    std::vector<std::int32_t> events;
    IVec<D> p{};
    for (std::int64_t pr = rr.begin(); pr != rr.end(); ++pr) {
      std::int64_t t = pr;
      for (int a = 1; a < D; ++a) p[a] = t % pdims[a], t /= pdims[a];
      // Voxel row h: bit a-1 of h picks p[a] - 1 or p[a].
      std::array<std::int64_t, H> row{};
      bool any = false;
      events.clear();
      for (int h = 0; h < H; ++h) {
        IVec<D> q = p;
        for (int a = 1; a < D; ++a) q[a] = p[a] - 1 + ((h >> (a - 1)) & 1);
        row[static_cast<std::size_t>(h)] = voxel_row<D>(q, dims);
        if (row[static_cast<std::size_t>(h)] < 0) continue;
        const auto r = static_cast<std::size_t>(row[static_cast<std::size_t>(h)]);
        for (std::int64_t k = first[r]; k < first[r + 1]; ++k) {
          const Run& u = run[static_cast<std::size_t>(k)];
          events.insert(events.end(), {u.x0, u.x0 + 1, u.x1, u.x1 + 1});
          any = true;
        }
      }
      if (!any) continue;
      events.push_back(0);
      events.push_back(static_cast<std::int32_t>(nx));
      std::sort(events.begin(), events.end());
      events.erase(std::unique(events.begin(), events.end()), events.end());
      while (events.back() > nx) events.pop_back();
      // Per voxel row and side (x - 1, x): the first run not ending at or before the voxel.
      std::array<std::array<std::int64_t, 2>, H> cursor{};
      for (int h = 0; h < H; ++h)
        if (row[static_cast<std::size_t>(h)] >= 0)
          cursor[static_cast<std::size_t>(h)].fill(first[static_cast<std::size_t>(row[static_cast<std::size_t>(h)])]);
      for (std::size_t e = 0; e < events.size(); ++e) {
        const std::int64_t x = events[e];
        const std::int64_t length = (e + 1 < events.size() ? events[e + 1] : nx + 1) - x;
        p[0] = x;
        // Corner c: voxel x - 1 + (c & 1) of voxel row c >> 1; its component or -1.
        std::array<std::int32_t, (1 << D)> cc;
        bool labelled = false;
        for (int c = 0; c < (1 << D); ++c) {
          const int h = c >> 1, side = c & 1;
          cc[static_cast<std::size_t>(c)] = -1;
          if (row[static_cast<std::size_t>(h)] < 0) continue;
          const std::int64_t vx = x - 1 + side, end = first[static_cast<std::size_t>(row[static_cast<std::size_t>(h)]) + 1];
          auto& k = cursor[static_cast<std::size_t>(h)][static_cast<std::size_t>(side)];
          while (k < end && run[static_cast<std::size_t>(k)].x1 <= vx) ++k;
          if (k < end && run[static_cast<std::size_t>(k)].x0 <= vx) cc[static_cast<std::size_t>(c)] = comp[static_cast<std::size_t>(k)], labelled = true;
        }
        if (!labelled) continue;
        for (int S = 0; S < (1 << D); ++S) {
          bool valid = true;
          for (int a = 0; a < D; ++a)
            if ((S >> a & 1) && p[a] >= dims[a]) valid = false;
          if (!valid) continue;
          std::int32_t seen[1 << D];
          int nseen = 0;
          for (int c = 0; c < (1 << D); ++c) {
            if ((c & S) != S) continue;
            const std::int32_t v = cc[static_cast<std::size_t>(c)];
            if (v < 0) continue;
            bool dup = false;
            for (int k = 0; k < nseen; ++k) dup |= seen[k] == v;
            if (!dup) seen[nseen++] = v;
          }
          const std::int64_t sign = (__builtin_popcount(static_cast<unsigned>(S)) & 1) ? -length : length;
          for (int k = 0; k < nseen; ++k) chi[static_cast<std::size_t>(seen[k])] += sign;
        }
      }
    }
  });
  std::vector<std::int64_t> chi(ncomp, 0);
  chi_local.combine_each([&](const std::vector<std::int64_t>& c) {
    for (std::size_t i = 0; i < ncomp; ++i) chi[i] += c[i];
  });

  // Materials in label order.
  std::vector<std::int64_t> label_cells(kMaxLabel + 1, 0);
  for (std::int64_t i = 0; i < nruns; ++i)
    label_cells[run_label[static_cast<std::size_t>(i)]] += run[static_cast<std::size_t>(i)].x1 - run[static_cast<std::size_t>(i)].x0;
  std::vector<std::int32_t> mat_index(kMaxLabel + 1, -1);
  std::vector<MaterialTopology> out;
  for (int l = 0; l <= kMaxLabel; ++l) {
    if (label_cells[static_cast<std::size_t>(l)] == 0) continue;
    mat_index[static_cast<std::size_t>(l)] = static_cast<std::int32_t>(out.size());
    MaterialTopology m;
    m.label = l;
    m.cells = label_cells[static_cast<std::size_t>(l)];
    out.push_back(m);
  }
  for (std::size_t c = 0; c < ncomp; ++c)
    out[static_cast<std::size_t>(mat_index[comp_label[c]])].region.euler.push_back(chi[c]);
  for (auto& m : out) std::sort(m.region.euler.begin(), m.region.euler.end());
  return out;
}

template std::vector<MaterialTopology> region_invariants<2>(const std::vector<Label>&, const IVec<2>&, Label);
template std::vector<MaterialTopology> region_invariants<3>(const std::vector<Label>&, const IVec<3>&, Label);

}  // namespace hord::detail
