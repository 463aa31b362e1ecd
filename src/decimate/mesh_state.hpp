// The tetrahedral mesh being decimated and the star of a vertex, shared by the
// acceptance rules (quality_rule, strata, link_conditions, embedding,
// fidelity_witnesses, single_manifold) and the driver (decimate.cpp).
//
// Points never move (a half-edge collapse a -> b only relabels a's
// tetrahedra), so reading any point's position is always safe; tetrahedra and
// per-vertex lists change only inside the region of the block being decimated.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "decimate/vertex_lists.hpp"
#include "hord/image.hpp"
#include "octree/rooted_grid.hpp"

namespace hord::decimate {

using L3 = octree::Lattice<3>;
constexpr std::int32_t kOutside = -1;  // the unmeshed outside, as a material of the strata
constexpr std::int32_t kOmega = -2;    // the dummy vertex coned over a complex's boundary

struct TriKey {
  std::int32_t a, b, c;  // sorted
  bool operator==(const TriKey&) const = default;
  bool operator<(const TriKey& o) const { return a != o.a ? a < o.a : (b != o.b ? b < o.b : c < o.c); }
};
inline TriKey tri_key(std::int32_t x, std::int32_t y, std::int32_t z) {
  if (x > y) std::swap(x, y);
  if (y > z) std::swap(y, z);
  if (x > y) std::swap(x, y);
  return {x, y, z};
}

struct State {
  std::vector<L3> pts;     // half-voxel lattice, root-local
  std::vector<Vec<3>> u;   // u-space
  std::vector<std::array<std::int32_t, 4>> tets;
  std::vector<std::int32_t> lab;
  std::vector<char> alive;
  VertexLists inc;         // vertex -> tetrahedra (alive or not: filter with `alive`)

  bool has(std::int32_t t, std::int32_t v) const {
    const auto& c = tets[static_cast<std::size_t>(t)];
    return c[0] == v || c[1] == v || c[2] == v || c[3] == v;
  }
};

// A face around vertex v: the other two vertices and the labels on its sides.
struct Face {
  std::int32_t x, y;    // x < y
  std::int32_t l0, l1;  // l1 = kOutside for a face on the outer boundary
  std::int32_t t0;      // a tetrahedron holding it
};

// The alive tetrahedra around v.
inline void tets_of(const State& s, std::int32_t v, std::vector<std::int32_t>& out) {
  out.clear();
  for (const std::int32_t* p = s.inc.begin(static_cast<std::size_t>(v)); p != s.inc.end(static_cast<std::size_t>(v)); ++p)
    if (s.alive[static_cast<std::size_t>(*p)]) out.push_back(*p);
}

// The two vertices of tetrahedron c (holding a and b) off the edge ab.
inline std::array<std::int32_t, 2> off_edge(const std::array<std::int32_t, 4>& c, std::int32_t a, std::int32_t b) {
  std::array<std::int32_t, 2> o{};
  int k = 0;
  for (auto w : c)
    if (w != a && w != b) o[static_cast<std::size_t>(k++)] = w;
  return o;
}

// The faces containing v, each once, from its tetrahedra `tv`, sorted by
// (x, y); `scratch` is reused storage. The other vertices get local ranks
// (in the order of their ids) so that a face and its tetrahedron pack into one
// integer key: one integer sort instead of a sort of records.
struct FaceScratch {
  std::vector<std::uint64_t> keys;      // rank(x) << 48 | rank(y) << 32 | t
  std::vector<std::int32_t> verts;      // the star's other vertices, by rank
  std::vector<std::int32_t> table;      // open addressing: vertex id + 1, 0 = empty
  std::vector<std::uint16_t> slot_rank; // rank of the vertex in table slot
};
inline void faces_of(const State& s, std::int32_t v, const std::vector<std::int32_t>& tv, std::vector<Face>& out,
                     FaceScratch& scratch) {
  out.clear();
  if (tv.empty()) return;
  auto& verts = scratch.verts;
  auto& table = scratch.table;
  std::size_t cap = 64;
  while (cap < 6 * tv.size()) cap *= 2;  // at most 3 new vertices per tetrahedron, load <= 1/2
  table.assign(cap, 0);
  scratch.slot_rank.resize(cap);
  const std::size_t mask = cap - 1;
  auto slot_of = [&](std::int32_t x) {
    std::size_t h = (static_cast<std::uint32_t>(x) * 2654435761u) & mask;
    while (table[h] != 0 && table[h] != x + 1) h = (h + 1) & mask;
    return h;
  };
  verts.clear();
  for (auto t : tv)
    for (auto w : s.tets[static_cast<std::size_t>(t)]) {
      if (w == v) continue;
      const std::size_t h = slot_of(w);
      if (table[h] == 0) table[h] = w + 1, verts.push_back(w);
    }
  std::sort(verts.begin(), verts.end());
  if (verts.size() >= 65536) throw std::length_error("faces_of: a star with 65536 or more vertices");
  for (std::size_t r = 0; r < verts.size(); ++r) scratch.slot_rank[slot_of(verts[r])] = static_cast<std::uint16_t>(r);
  auto& keys = scratch.keys;
  keys.clear();
  for (auto t : tv) {
    const auto& c = s.tets[static_cast<std::size_t>(t)];
    std::uint64_t r[3];
    int k = 0;
    for (auto w : c)
      if (w != v) r[k++] = scratch.slot_rank[slot_of(w)];
    auto pack = [&](std::uint64_t x, std::uint64_t y) {
      return (x < y ? (x << 48 | y << 32) : (y << 48 | x << 32)) | static_cast<std::uint32_t>(t);
    };
    keys.push_back(pack(r[0], r[1]));
    keys.push_back(pack(r[0], r[2]));
    keys.push_back(pack(r[1], r[2]));
  }
  std::sort(keys.begin(), keys.end());
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && (keys[j] >> 32) == (keys[i] >> 32)) ++j;
    const auto t0 = static_cast<std::int32_t>(keys[i] & 0xffffffffu);
    const std::int32_t l0 = s.lab[static_cast<std::size_t>(t0)];
    const std::int32_t l1 = j - i >= 2 ? s.lab[static_cast<std::size_t>(keys[i + 1] & 0xffffffffu)] : kOutside;
    out.push_back({verts[static_cast<std::size_t>(keys[i] >> 48)], verts[static_cast<std::size_t>((keys[i] >> 32) & 0xffffu)], l0, l1, t0});
    i = j;
  }
}

template <class T>
void sort_unique(std::vector<T>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

// The star of a vertex: its alive tetrahedra and faces.
struct Star {
  std::int32_t v = -1;
  std::vector<std::int32_t> tets;
  std::vector<Face> faces;
  void build(const State& s, std::int32_t vertex, FaceScratch& scratch) {
    build_tets(s, vertex);
    build_faces(s, scratch);
  }
  // In two steps: the tetrahedra are enough for the quality rule.
  void build_tets(const State& s, std::int32_t vertex) {
    v = vertex;
    tets_of(s, vertex, tets);
  }
  void build_faces(const State& s, FaceScratch& scratch) { faces_of(s, v, tets, faces, scratch); }
};

// An axis-aligned box of the lattice: the region a block may read and edit.
struct Region {
  L3 lo{}, hi{};  // half-open [lo, hi)
  bool everything = true;
  bool contains(const L3& p) const {
    if (everything) return true;
    for (int a = 0; a < 3; ++a)
      if (p[a] < lo[a] || p[a] >= hi[a]) return false;
    return true;
  }
};

}  // namespace hord::decimate
