#include "surface/surface_build.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <tuple>

#include "geometry/predicates.hpp"
#include "util/first_appearance.hpp"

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
  // Triangles by chunks of consecutive leaves, then of consecutive faces, each
  // chunk into its own vector (per-thread vectors grown and then concatenated
  // held the triangles two or three times over: the surface was refinement's
  // second memory peak).
  constexpr std::size_t kLeafChunk = 4096, kFaceChunk = 16384;
  const std::size_t leaf_chunks = (t.size() + kLeafChunk - 1) / kLeafChunk;
  const std::size_t face_chunks = (an.faces.size() + kFaceChunk - 1) / kFaceChunk;
  std::vector<std::vector<Tri>> chunks(leaf_chunks + face_chunks);
  // Fans inside two-material leaves.
  tbb::parallel_for(std::size_t(0), leaf_chunks, [&](std::size_t ch) {
    auto& out = chunks[ch];
    for (std::size_t i = ch * kLeafChunk; i < std::min(t.size(), (ch + 1) * kLeafChunk); ++i) {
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
  tbb::parallel_for(std::size_t(0), face_chunks, [&](std::size_t ch) {
    auto& out = chunks[leaf_chunks + ch];
    for (std::size_t k = ch * kFaceChunk; k < std::min(an.faces.size(), (ch + 1) * kFaceChunk); ++k) {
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
  // Deterministic order, whatever the scheduling: by the sorted vertices, then
  // by everything else (so only identical triangles tie). The vertices as
  // ordered keys: the same order as comparing them as arrays.
  struct Keyed {
    std::array<std::uint64_t, 3> key;
    std::uint32_t chunk, index;
  };
  std::vector<std::size_t> first(chunks.size() + 1, 0);
  for (std::size_t c = 0; c < chunks.size(); ++c) first[c + 1] = first[c] + chunks[c].size();
  std::vector<Keyed> order(first.back());
  tbb::parallel_for(std::size_t(0), chunks.size(), [&](std::size_t c) {
    for (std::size_t k = 0; k < chunks[c].size(); ++k) {
      Keyed& o = order[first[c] + k];
      for (int j = 0; j < 3; ++j) o.key[static_cast<std::size_t>(j)] = octree::ordered_key(chunks[c][k].v[static_cast<std::size_t>(j)]);
      std::sort(o.key.begin(), o.key.end());
      o.chunk = static_cast<std::uint32_t>(c), o.index = static_cast<std::uint32_t>(k);
    }
  });
  auto tri_of = [&](const Keyed& o) -> const Tri& { return chunks[o.chunk][o.index]; };
  tbb::parallel_sort(order.begin(), order.end(), [&](const Keyed& a, const Keyed& b) {
    if (a.key != b.key) return a.key < b.key;
    const Tri &x = tri_of(a), &y = tri_of(b);
    return std::tie(x.v, x.sides, x.owners) < std::tie(y.v, y.sides, y.owners);
  });
  // Points numbered by first appearance in that order (in parallel: the same
  // numbers as one pass).
  LatticeSurface out;
  const std::size_t nt = order.size();
  out.tris.resize(nt);
  std::vector<std::size_t> fresh;
  fresh.reserve(nt / 2 + 16);
  util::FirstAppearance numbering;
  numbering.reserve(nt / 2 + 16);
  numbering.number(
      3 * nt, [&](std::size_t i) { return pack(tri_of(order[i / 3]).v[i % 3]); },
      [&](std::size_t i) -> std::int32_t& { return out.tris[i / 3][i % 3]; }, fresh);
  out.points.resize(fresh.size());
  out.sides.resize(nt);
  out.owners.resize(nt);
  tbb::parallel_for(std::size_t(0), fresh.size(), [&](std::size_t k) { out.points[k] = tri_of(order[fresh[k] / 3]).v[fresh[k] % 3]; });
  tbb::parallel_for(std::size_t(0), nt, [&](std::size_t k) {
    const Tri& tr = tri_of(order[k]);
    out.sides[k] = tr.sides;
    out.owners[k] = tr.owners;
  });
  return out;
}

}  // namespace hord::surface
