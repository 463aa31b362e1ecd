// The tetrahedral mesh being decimated and the star of a vertex, shared by the
// acceptance rules (quality_rule, strata, link_conditions, embedding,
// fidelity_witnesses, single_manifold) and the driver (decimate.cpp).
//
// Points never move (a half-edge collapse a -> b only relabels a's
// tetrahedra), so reading any point's position is always safe; tetrahedra and
// per-vertex lists change only inside the region of the block being decimated.
#pragma once
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <vector>

#include "decimate/vertex_lists.hpp"
#include "hord/image.hpp"
#include "octree/rooted_grid.hpp"
#include "util/flat_key_index.hpp"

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
  std::array<double, 3> u0{};  // u-space of lattice point 0: the root's origin (RootedGrid::to_u)
  std::vector<std::array<std::int32_t, 4>> tets;
  std::vector<std::int32_t> lab;
  std::vector<char> alive;
  VertexLists inc;         // vertex -> tetrahedra (alive or not: filter with `alive`)

  // Point v in u-space: RootedGrid::to_u, exact (halves of small integers),
  // so computed where it is read (18 MB of stored copies on aal).
  template <class I>
  Vec<3> u(I v) const {
    const L3& p = pts[static_cast<std::size_t>(v)];
    return {u0[0] + 0.5 * p[0], u0[1] + 0.5 * p[1], u0[2] + 0.5 * p[2]};
  }
  bool has(std::int32_t t, std::int32_t v) const {
    const auto& c = tets[static_cast<std::size_t>(t)];
    return c[0] == v || c[1] == v || c[2] == v || c[3] == v;
  }
};

// A face around vertex v: the other two vertices and the labels on its sides.
struct Face {
  std::int32_t x, y;    // x < y
  std::int32_t l0, l1;  // l1 = kOutside for a face on the outer boundary
  std::int32_t t0;      // a tetrahedron holding it (-1 in a sub-complex's star when unknown)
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

// The faces containing v, each once, from its tetrahedra `tv`, in the order
// of (x, y), each with the two lowest tetrahedra holding it (a face is in at
// most two of a valid mesh's); `scratch` is reused storage.
//
// faces_of ranks v's link vertices (sorted, at most kRankedLink of them) and
// keeps, per link vertex, a bit mask of the higher-ranked ones it shares a
// face with: reading the masks in rank order lists the faces sorted, with no
// hashing and no sort of the faces. A larger link takes faces_of_hashed: each
// face found in a small flat index, then the distinct faces sorted. Both give
// the same faces in the same order (tested on every star of several meshes).
struct FaceScratch {
  struct F {
    std::uint64_t key;    // x << 32 | y, x < y
    std::int32_t t0, t1;  // the tetrahedra holding it (t0 < t1; t1 = -1 when one)
  };
  std::vector<F> fs;
  util::FlatKeyIndex index{256};  // key -> position in fs
  // The ranked path: per mesh vertex, epoch << 7 | rank (the rank set once
  // the link is sorted); the link sorted; per rank its mask of higher ranks
  // with a face, and the face's position in fs at slot[i][j] (its key unused).
  static constexpr int kRankedLink = 64;
  std::vector<std::uint32_t> mark;
  std::uint32_t epoch = 0;
  std::vector<std::int32_t> link;
  std::array<std::uint64_t, kRankedLink> mask{};
  std::vector<std::int32_t> slot;  // kRankedLink^2, allocated on first use
};

// Keeps the two lowest tetrahedra of a face.
inline void add_holder(FaceScratch::F& f, std::int32_t t) {
  if (t < f.t0) f.t1 = f.t0, f.t0 = t;
  else if (f.t1 < 0 || t < f.t1) f.t1 = t;
}

// The face (v, x, y) held by f's tetrahedra, with their labels.
inline Face labelled_face(const State& s, std::int32_t x, std::int32_t y, const FaceScratch::F& f) {
  const std::int32_t l1 = f.t1 >= 0 ? s.lab[static_cast<std::size_t>(f.t1)] : kOutside;
  return {x, y, s.lab[static_cast<std::size_t>(f.t0)], l1, f.t0};
}

inline void faces_of_hashed(const State& s, std::int32_t v, const std::vector<std::int32_t>& tv, std::vector<Face>& out,
                            FaceScratch& scratch) {
  auto& fs = scratch.fs;
  fs.clear();
  scratch.index.clear();
  auto key = [](std::int32_t x, std::int32_t y) {
    return x < y ? (static_cast<std::uint64_t>(x) << 32) | static_cast<std::uint32_t>(y)
                 : (static_cast<std::uint64_t>(y) << 32) | static_cast<std::uint32_t>(x);
  };
  auto insert = [&](std::uint64_t k, std::int32_t t) {
    bool added = false;
    const std::int32_t e = scratch.index.find_or_add(k, static_cast<std::int32_t>(fs.size()), added);
    if (added) return fs.push_back({k, t, -1});
    add_holder(fs[static_cast<std::size_t>(e)], t);
  };
  for (auto t : tv) {
    const auto& c = s.tets[static_cast<std::size_t>(t)];
    std::int32_t o[3];
    int k = 0;
    for (auto w : c)
      if (w != v) o[k++] = w;
    insert(key(o[0], o[1]), t);
    insert(key(o[0], o[2]), t);
    insert(key(o[1], o[2]), t);
  }
  // Distinct keys: an insertion sort for a star's few dozen faces (aal: the
  // stratum and b's star steps, which build the faces, 7 % fewer cycles).
  if (fs.size() <= 64) {
    for (std::size_t i = 1; i < fs.size(); ++i) {
      const FaceScratch::F f = fs[i];
      std::size_t j = i;
      for (; j > 0 && fs[j - 1].key > f.key; --j) fs[j] = fs[j - 1];
      fs[j] = f;
    }
  } else {
    std::sort(fs.begin(), fs.end(), [](const FaceScratch::F& p, const FaceScratch::F& q) { return p.key < q.key; });
  }
  out.clear();
  for (const auto& f : fs)
    out.push_back(labelled_face(s, static_cast<std::int32_t>(f.key >> 32), static_cast<std::int32_t>(f.key & 0xffffffffu), f));
}

inline void faces_of(const State& s, std::int32_t v, const std::vector<std::int32_t>& tv, std::vector<Face>& out,
                     FaceScratch& scratch) {
  auto& mark = scratch.mark;
  if (mark.size() != s.pts.size()) mark.assign(s.pts.size(), 0), scratch.epoch = 0;
  if (++scratch.epoch >= (std::uint32_t(1) << 25)) std::fill(mark.begin(), mark.end(), 0), scratch.epoch = 1;
  const std::uint32_t ep = scratch.epoch << 7;
  auto seen = [&](std::int32_t x) { return (mark[static_cast<std::size_t>(x)] & ~std::uint32_t(127)) == ep; };
  // The link's vertices, each once, then ranked in increasing order.
  auto& link = scratch.link;
  link.clear();
  for (auto t : tv)
    for (auto w : s.tets[static_cast<std::size_t>(t)])
      if (w != v && !seen(w)) {
        mark[static_cast<std::size_t>(w)] = ep;
        link.push_back(w);
      }
  const std::size_t n = link.size();
  if (n > static_cast<std::size_t>(FaceScratch::kRankedLink)) return faces_of_hashed(s, v, tv, out, scratch);
  for (std::size_t i = 1; i < n; ++i) {
    const std::int32_t x = link[i];
    std::size_t j = i;
    for (; j > 0 && link[j - 1] > x; --j) link[j] = link[j - 1];
    link[j] = x;
  }
  for (std::size_t i = 0; i < n; ++i) mark[static_cast<std::size_t>(link[i])] = ep | static_cast<std::uint32_t>(i);
  auto rank = [&](std::int32_t x) { return static_cast<int>(mark[static_cast<std::size_t>(x)] & 127u); };
  if (scratch.slot.empty()) scratch.slot.resize(static_cast<std::size_t>(FaceScratch::kRankedLink) * FaceScratch::kRankedLink);
  auto& mask = scratch.mask;
  std::fill(mask.begin(), mask.begin() + static_cast<std::ptrdiff_t>(n), 0);
  auto& fs = scratch.fs;
  fs.clear();
  auto insert = [&](int i, int j, std::int32_t t) {  // i < j
    std::int32_t& at = scratch.slot[static_cast<std::size_t>(i) * FaceScratch::kRankedLink + static_cast<std::size_t>(j)];
    const std::uint64_t bit = std::uint64_t(1) << j;
    if (mask[static_cast<std::size_t>(i)] & bit) return add_holder(fs[static_cast<std::size_t>(at)], t);
    mask[static_cast<std::size_t>(i)] |= bit;
    at = static_cast<std::int32_t>(fs.size());
    fs.push_back({0, t, -1});
  };
  for (auto t : tv) {
    int r[3];
    int k = 0;
    for (auto w : s.tets[static_cast<std::size_t>(t)])
      if (w != v) r[k++] = rank(w);
    if (r[0] > r[1]) std::swap(r[0], r[1]);
    if (r[1] > r[2]) std::swap(r[1], r[2]);
    if (r[0] > r[1]) std::swap(r[0], r[1]);
    insert(r[0], r[1], t);
    insert(r[0], r[2], t);
    insert(r[1], r[2], t);
  }
  // In rank order: sorted by (x, y).
  out.clear();
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint64_t m = mask[i]; m; m &= m - 1) {
      const int j = std::countr_zero(m);
      const FaceScratch::F& f = fs[static_cast<std::size_t>(scratch.slot[i * FaceScratch::kRankedLink + static_cast<std::size_t>(j)])];
      out.push_back(labelled_face(s, link[i], link[static_cast<std::size_t>(j)], f));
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

// The face (st.v, x, y) of a star (its faces are sorted by (x, y)), or null.
inline const Face* find_face(const Star& st, std::int32_t x, std::int32_t y) {
  if (x > y) std::swap(x, y);
  const auto it = std::lower_bound(st.faces.begin(), st.faces.end(), std::pair{x, y},
                                   [](const Face& f, const std::pair<std::int32_t, std::int32_t>& k) {
                                     return f.x != k.first ? f.x < k.first : f.y < k.second;
                                   });
  return it != st.faces.end() && it->x == x && it->y == y ? &*it : nullptr;
}

// The half-edge collapse a -> b on the mesh (sa: a's star): a's tetrahedra
// holding b die, the others take b for a. (The indexes over the mesh, e.g.
// the outer boundary's, are updated by their owners before this.)
inline void apply_collapse(State& s, const Star& sa, std::int32_t b) {
  const std::int32_t a = sa.v;
  for (auto t : sa.tets) {
    auto& c = s.tets[static_cast<std::size_t>(t)];
    if (s.has(t, b)) {
      s.alive[static_cast<std::size_t>(t)] = 0;
      for (auto v : c)
        if (v != a) s.inc.remove(static_cast<std::size_t>(v), t);
      continue;
    }
    for (auto& v : c)
      if (v == a) v = b;
    s.inc.add(static_cast<std::size_t>(b), t);
  }
  s.inc.clear(static_cast<std::size_t>(a));
}

// Calls f(chunk, v, star of v) for every vertex: chunks of kStarChunk
// consecutive vertices in parallel, each in vertex order, so per-chunk results
// concatenated in chunk order come out in vertex order (as a sequential loop's).
constexpr std::size_t kStarChunk = 16384;
inline std::size_t star_chunks(const State& s) { return (s.pts.size() + kStarChunk - 1) / kStarChunk; }
template <class F>
void for_each_star(const State& s, F&& f) {
  tbb::enumerable_thread_specific<FaceScratch> scratch;  // its marks span the mesh: one per thread, not per chunk
  tbb::parallel_for(std::size_t(0), star_chunks(s), [&](std::size_t ch) {
    Star st;
    FaceScratch& fs = scratch.local();
    const std::size_t end = std::min(s.pts.size(), (ch + 1) * kStarChunk);
    for (std::size_t v = ch * kStarChunk; v < end; ++v) {
      st.build(s, static_cast<std::int32_t>(v), fs);
      f(ch, static_cast<std::int32_t>(v), st);
    }
  });
}

// A face between two different labels (l1 = kOutside on the outer boundary).
struct LabelledFace {
  TriKey t;
  std::int32_t l0, l1;
};
// Every such face once (at its lowest vertex), in the order of that vertex,
// then of the face's key: one pass over the stars, shared by the setups of
// the fidelity witnesses and the outer-boundary index.
inline std::vector<LabelledFace> labelled_faces(const State& s) {
  std::vector<std::vector<LabelledFace>> found(star_chunks(s));
  for_each_star(s, [&](std::size_t ch, std::int32_t v, const Star& st) {
    for (const auto& f : st.faces)
      if (f.l0 != f.l1 && v < std::min(f.x, f.y)) found[ch].push_back({tri_key(v, f.x, f.y), f.l0, f.l1});
  });
  std::size_t n = 0;
  for (const auto& c : found) n += c.size();
  std::vector<LabelledFace> out;
  out.reserve(n);
  for (auto& c : found) {
    out.insert(out.end(), c.begin(), c.end());
    c = {};
  }
  return out;
}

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
