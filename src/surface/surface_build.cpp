#include "surface/surface_build.hpp"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <tuple>

#include "geometry/predicates.hpp"
#include "util/flat_key_index.hpp"

namespace hord::surface {

namespace {
using geom::i128;

struct Tri {
  std::array<Lattice<3>, 3> v;
  std::array<Label, 2> sides;
  std::array<std::int64_t, 2> owners;
};

// Normal of (a, b, c) dotted with (w - a), exactly.
i128 side_of(const Lattice<3>& a, const Lattice<3>& b, const Lattice<3>& c, const Lattice<3>& w) {
  const i128 ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const i128 vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const i128 nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  return nx * (w[0] - a[0]) + ny * (w[1] - a[1]) + nz * (w[2] - a[2]);
}

std::uint64_t pack(const Lattice<3>& p) {
  return static_cast<std::uint64_t>(p[0]) | static_cast<std::uint64_t>(p[1]) << 21 | static_cast<std::uint64_t>(p[2]) << 42;
}
}  // namespace

LatticeSurface build_surface(const LinearTree<3>& t, const Analysis& an) {
  tbb::combinable<std::vector<Tri>> local;
  // Fans inside two-material leaves.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, t.size(), 64), [&](const auto& r) {
    auto& out = local.local();
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const auto& ls = an.leaf_labels[i];
      if (ls.n != 2) continue;
      const auto sec = leaf_sectors(t, an, i);
      const Point<3> A = t.anchor(i);
      const std::int32_t s = t.leaf_size(i);
      const Lattice<3> C{2 * A[0] + s, 2 * A[1] + s, 2 * A[2] + s};
      for (const auto& e : sector_edges(sec, nullptr)) {
        const auto& x = sec[static_cast<std::size_t>(e.s0)];
        const auto& y = sec[static_cast<std::size_t>(e.s1)];
        if (x.label == y.label) continue;
        const Sector& low = x.label < y.label ? x : y;
        // The low sector's vertex off the edge lies on the low side.
        Lattice<3> w = low.centre;
        for (const auto& q : {low.centre, low.v, low.w})
          if (q != e.a && q != e.b) w = q;
        Tri tr{{C, e.a, e.b}, {ls.a, ls.b}, {static_cast<std::int64_t>(i), -1}};
        if (side_of(C, e.a, e.b, w) > 0) std::swap(tr.v[1], tr.v[2]);
        out.push_back(tr);
      }
    }
  });
  // Face sectors between different labels.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, an.faces.size(), 256), [&](const auto& r) {
    auto& out = local.local();
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      const auto& f = an.faces[k];
      const FaceFan fan = face_fan(f, an.face_info[k]);
      const std::size_t m = fan.ring.size();
      for (std::size_t j = 0; j < m; ++j) {
        const Label lb = pair_below(fan.sector[j]), la = pair_above(fan.sector[j]);
        if (lb == la) continue;
        // The fan runs counterclockwise seen from +axis: normal +axis, from below into above.
        Tri tr{{fan.centre, fan.ring[j], fan.ring[(j + 1) % m]}, {std::min(lb, la), std::max(lb, la)}, {-1, -1}};
        if (lb > la) std::swap(tr.v[1], tr.v[2]);
        std::array<std::int64_t, 2> own{-1, -1};
        int n = 0;
        for (std::int64_t leaf : {f.below, f.above})
          if (leaf >= 0 && t.leaf_size(static_cast<std::size_t>(leaf)) == f.size) own[static_cast<std::size_t>(n++)] = leaf;
        tr.owners = own;
        out.push_back(tr);
      }
    }
  });
  std::vector<Tri> tris;
  local.combine_each([&](std::vector<Tri>& v) { tris.insert(tris.end(), v.begin(), v.end()); });
  // Deterministic order, whatever the scheduling: by the sorted vertices, then
  // by everything else (so only identical triangles tie).
  struct Keyed {
    std::array<Lattice<3>, 3> key;
    std::uint32_t tri;
  };
  std::vector<Keyed> order(tris.size());
  tbb::parallel_for(std::size_t(0), tris.size(), [&](std::size_t k) {
    order[k].key = tris[k].v;
    std::sort(order[k].key.begin(), order[k].key.end());
    order[k].tri = static_cast<std::uint32_t>(k);
  });
  tbb::parallel_sort(order.begin(), order.end(), [&](const Keyed& a, const Keyed& b) {
    if (a.key != b.key) return a.key < b.key;
    const Tri &x = tris[a.tri], &y = tris[b.tri];
    return std::tie(x.v, x.sides, x.owners) < std::tie(y.v, y.sides, y.owners);
  });
  LatticeSurface out;
  util::FlatKeyIndex index;
  index.reserve(tris.size() / 2 + 16);
  out.tris.reserve(tris.size());
  out.sides.reserve(tris.size());
  out.owners.reserve(tris.size());
  for (const auto& o : order) {
    const Tri& tr = tris[o.tri];
    std::array<std::int32_t, 3> ids{};
    for (int j = 0; j < 3; ++j) {
      bool fresh = false;
      ids[static_cast<std::size_t>(j)] = index.find_or_add(pack(tr.v[static_cast<std::size_t>(j)]), static_cast<std::int32_t>(out.points.size()), fresh);
      if (fresh) out.points.push_back(tr.v[static_cast<std::size_t>(j)]);
    }
    out.tris.push_back(ids);
    out.sides.push_back(tr.sides);
    out.owners.push_back(tr.owners);
  }
  return out;
}

}  // namespace hord::surface
