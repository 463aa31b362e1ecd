#include "surface/analysis.hpp"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <atomic>

#include "check/complex_invariants.hpp"
#include "check/pixel_invariants.hpp"
#include "surface/disk_test.hpp"
#include "util/concatenate.hpp"

namespace hord::surface {

namespace {

void mark(std::vector<char>& split, std::int64_t leaf) {
  if (leaf >= 0) __atomic_store_n(&split[static_cast<std::size_t>(leaf)], 1, __ATOMIC_RELAXED);
}

struct UF {
  std::vector<int> p;
  explicit UF(std::size_t n) { reset(n); }
  void reset(std::size_t n) {
    p.resize(n);
    for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<int>(i);
  }
  int find(int x) {
    while (p[static_cast<std::size_t>(x)] != x) x = p[static_cast<std::size_t>(x)] = p[static_cast<std::size_t>(p[static_cast<std::size_t>(x)])];
    return x;
  }
  void unite(int a, int b) { p[static_cast<std::size_t>(find(a))] = find(b); }
};

bool uniform(const std::vector<LabelSet>& ls, std::int64_t leaf) {
  return leaf < 0 || ls[static_cast<std::size_t>(leaf)].n == 1;
}
Label uniform_label(const std::vector<LabelSet>& ls, std::int64_t leaf, Label bg) {
  return leaf < 0 ? bg : ls[static_cast<std::size_t>(leaf)].a;
}
// An unordered label pair as one key: the pair type of (smaller, larger).
PairType pair_key(Label x, Label y) { return make_pair_type(std::min(x, y), std::max(x, y)); }

// ------------------------------------------------------------------ edges

EdgeInfo analyse_edge(const MinEdge& e, const LinearTree<3>& t, const RootedGrid<3>& g,
                      const std::vector<LabelSet>& ls, std::vector<char>& split, std::atomic<std::int64_t>& reason) {
  EdgeInfo info;
  bool all_uniform = true;
  for (auto n : e.around) all_uniform &= uniform(ls, n);
  if (all_uniform || e.length == 1) return info;
  // The labels around the edge at its two ends: if they differ, the image
  // boundary crosses the edge and the coarse surface crosses it at its midpoint.
  const int b = (e.axis + 1) % 3, c = (e.axis + 2) % 3;
  const int qb[4] = {-1, 0, 0, -1}, qc[4] = {-1, -1, 0, 0};
  auto tuple_at = [&](std::int32_t k) {
    std::uint64_t tuple = 0;
    for (int q = 0; q < 4; ++q) {
      Point<3> p = e.anchor;
      p[e.axis] += k;
      p[b] += qb[q];
      p[c] += qc[q];
      tuple = tuple << 16 | g.at(p);
    }
    return tuple;
  };
  if (tuple_at(0) == tuple_at(e.length - 1)) return info;
  // The midpoint of an edge that is only half of a bigger leaf's edge would be
  // a quarter point of that leaf (bad angles in its fill): there the crossing
  // is moved to the edge's lower end instead (see the face pieces).
  info.midpoint = e.full_in_all;
  (void)t;
  (void)split;
  (void)reason;
  return info;
}

// ------------------------------------------------------------------ faces

struct FaceGeom {
  int b, c;
  // Side k runs from corner k to corner k+1: its start offset and direction in (b, c).
  static constexpr int start[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  static constexpr int dir[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
};

// A failed face splits the leaves beside it that are as small as it (one-voxel
// faces are always representable: none).
void mark_face_leaves(const MinFace<3>& f, const LinearTree<3>& t, std::vector<char>& split) {
  if (f.size == 1) return;
  for (std::int64_t l : {f.below, f.above})
    if (l >= 0 && t.leaf_size(static_cast<std::size_t>(l)) == f.size) mark(split, l);
}

// side(axis, lower end, length) -> (the side is one minimal edge, it has a midpoint vertex)
template <class Side>
FaceInfo analyse_face(const MinFace<3>& f, const LinearTree<3>& t, const RootedGrid<3>& g,
                      const std::vector<LabelSet>& ls, Side&& side, std::vector<char>& split,
                      std::atomic<std::int64_t>& reason) {
  FaceInfo info;
  const int a = f.axis, b = (a + 1) % 3, c = (a + 2) % 3;
  const std::int32_t s = f.size;
  std::array<std::pair<bool, bool>, 4> edge_mid{};  // (side is one minimal edge, it has a midpoint)
  for (int k = 0; k < 4; ++k) {
    Point<3> p0 = f.anchor;
    p0[b] += FaceGeom::start[k][0] * s;
    p0[c] += FaceGeom::start[k][1] * s;
    Point<3> p1 = p0;
    p1[b] += FaceGeom::dir[k][0] * s;
    p1[c] += FaceGeom::dir[k][1] * s;
    const Point<3> lo = std::min(p0, p1);
    const int eaxis = FaceGeom::dir[k][0] != 0 ? b : c;
    edge_mid[k] = side(eaxis, lo, s);
    // A side split by a smaller leaf has a vertex at its middle.
    info.mid[k] = edge_mid[k].first ? edge_mid[k].second : true;
  }
  auto type_at = [&](std::int32_t u, std::int32_t v) {
    Point<3> p = f.anchor;
    p[b] += u;
    p[c] += v;
    Point<3> q = p;
    q[a] -= 1;
    return make_pair_type(g.at(q), g.at(p));
  };
  if (uniform(ls, f.below) && uniform(ls, f.above)) {
    const PairType ty = make_pair_type(uniform_label(ls, f.below, g.background), uniform_label(ls, f.above, g.background));
    for (auto& p : info.piece) p = {ty, ty};
    return info;
  }
  auto fail = [&] {
    info.ok = false;
    ++reason;
    mark_face_leaves(f, t, split);
  };
  // The sector over each piece of the perimeter takes a pixel's pair type: a
  // piece ending at an edge midpoint takes the pixel at its corner end (the
  // crossing sits at the midpoint); any other piece takes the pixel at its end
  // of larger coordinate (a crossing inside it is moved to its lower end, the
  // same way for every face around that edge).
  for (int k = 0; k < 4; ++k) {
    const bool plus = k < 2;  // sides 0, 1 run towards larger coordinates
    auto ring = [&](std::int32_t idx) {
      const std::int32_t u0 = FaceGeom::start[k][0] ? s - 1 : 0, v0 = FaceGeom::start[k][1] ? s - 1 : 0;
      return type_at(u0 + FaceGeom::dir[k][0] * idx, v0 + FaceGeom::dir[k][1] * idx);
    };
    const bool split_side = !edge_mid[k].first;  // two half edges, a vertex at the middle
    if (!info.mid[k]) {
      const PairType ty = ring(plus ? s - 1 : 0);
      info.piece[k] = {ty, ty};
    } else if (!split_side) {
      info.piece[k] = {ring(0), ring(s - 1)};  // the edge's own midpoint takes the crossing
    } else {
      const std::int32_t h = s / 2;
      info.piece[k] = plus ? std::array<PairType, 2>{ring(h - 1), ring(s - 1)} : std::array<PairType, 2>{ring(0), ring(h)};
    }
  }
  const FacePartition fp = face_partition(info.mid, info.piece);
  info.runs = fp.runs;
  if (!fp.ok) {
    fail();
    return info;
  }
  // Where a material continues through the face (the same label on both
  // sides), the coarse face must connect it the same way as the pixels do:
  // per such label, the same components with the same Euler characteristics.
  // (Pixels with different labels on the two sides, e.g. the treads of a
  // staircase crossing the face, are the surface itself and may shrink.)
  {
    using detail::GroupedCell;
    std::vector<Label> through;
    auto group_of = [&](Label l) {
      auto it = std::find(through.begin(), through.end(), l);
      if (it != through.end()) return static_cast<std::int32_t>(it - through.begin());
      through.push_back(l);
      return static_cast<std::int32_t>(through.size() - 1);
    };
    // Per pixel of the face: the group of the label continuing through it, or -1.
    thread_local std::vector<std::int32_t> image_groups;
    image_groups.assign(static_cast<std::size_t>(s) * static_cast<std::size_t>(s), -1);
    std::int64_t through_pixels = 0;
    for (std::int32_t v = 0; v < s; ++v)
      for (std::int32_t u = 0; u < s; ++u) {
        const PairType ty = type_at(u, v);
        if (pair_below(ty) != pair_above(ty)) continue;
        image_groups[static_cast<std::size_t>(u + s * v)] = group_of(pair_below(ty));
        ++through_pixels;
      }
    // The coarse sectors, in half-voxel units on the face: centre (s, s).
    const FaceFan fan = face_fan(f, info);
    std::vector<GroupedCell<3>> coarse_cells;
    auto local = [&](const Lattice<3>& p) {
      return static_cast<std::int64_t>(p[b] - 2 * f.anchor[b]) + (2 * s + 1) * static_cast<std::int64_t>(p[c] - 2 * f.anchor[c]);
    };
    const std::size_t m = fan.ring.size();
    bool unknown = false;
    for (std::size_t k = 0; k < m; ++k) {
      const PairType ty = fan.sector[k];
      if (pair_below(ty) != pair_above(ty)) continue;
      const Label l = pair_below(ty);
      if (std::find(through.begin(), through.end(), l) == through.end()) unknown = true;
      coarse_cells.push_back({group_of(l), {local(fan.centre), local(fan.ring[k]), local(fan.ring[(k + 1) % m])}});
    }
    const auto groups = static_cast<std::int32_t>(through.size());
    if (unknown) {
      fail();
      return info;
    }
    if (groups == 0) return info;  // no material continues through the face
    // One material through every pixel and every sector: both are the whole
    // (closed) face, one disk. The common case, without the invariants.
    if (groups == 1 && through_pixels == std::int64_t(s) * s && coarse_cells.size() == m) return info;
    const auto ii = detail::pixel_invariants(image_groups, s, s, groups);
    const auto ci = detail::complex_invariants<3>(std::move(coarse_cells), groups);
    for (std::int32_t g2 = 0; g2 < groups; ++g2)
      if (!(ii[static_cast<std::size_t>(g2)] == ci[static_cast<std::size_t>(g2)])) {
        fail();
        return info;
      }
  }
  return info;
}

// ------------------------------------------------------------------ leaves

// Euler characteristic of a union of closed unit cubes, counted at lattice
// points: 8 × (vertex − ½ edges + ¼ faces − ⅛ cubes) of the closure at a point,
// by the configuration of its 8 voxels (bit = dx + 2 dy + 4 dz).
const std::array<int, 256> kEulerContribution8 = [] {
  std::array<int, 256> t{};
  for (int c = 0; c < 256; ++c) {
    if (!c) continue;
    int edges = 0, faces = 0;
    for (int a = 0; a < 3; ++a)
      for (int d = 0; d < 2; ++d) {
        bool any = false;
        for (int bit = 0; bit < 8; ++bit) any |= ((c >> bit) & 1) && ((bit >> a) & 1) == d;
        edges += any;
      }
    for (int a = 0; a < 3; ++a)
      for (int b = a + 1; b < 3; ++b)
        for (int da = 0; da < 2; ++da)
          for (int db = 0; db < 2; ++db) {
            bool any = false;
            for (int bit = 0; bit < 8; ++bit) any |= ((c >> bit) & 1) && ((bit >> a) & 1) == da && ((bit >> b) & 1) == db;
            faces += any;
          }
    t[static_cast<std::size_t>(c)] = 8 - 4 * edges + 2 * faces - __builtin_popcount(static_cast<unsigned>(c));
  }
  return t;
}();

// The image inside the closed leaf against the coarse structure of the leaf:
// the single manifold condition, each material connected with χ 1 (the coarse
// cone is), and per label pair the same interface components and χ. `cycle`:
// a two-material leaf's interface cycle on its surface (surface_cycle_ok's).
bool leaf_conditions(const LinearTree<3>& t, std::size_t i, const RootedGrid<3>& g, const octree::LabelPyramid<3>& pyramid,
                     const LabelSet& ls, const std::vector<Sector>& sectors,
                     const std::vector<std::pair<Lattice<3>, Lattice<3>>>& cycle, std::atomic<std::int64_t>& manifold,
                     std::atomic<std::int64_t>& local_topology, char* voxels_ok = nullptr) {
  const bool voxels_known = voxels_ok && *voxels_ok;
  using detail::GroupedCell;
  const Point<3> A = t.anchor(i);
  const std::int32_t s = t.leaf_size(i);
  const std::int64_t n1 = s + 1;
  auto vid = [&](std::int32_t x, std::int32_t y, std::int32_t z) { return x + n1 * (y + n1 * static_cast<std::int64_t>(z)); };
  // A two-material leaf reads every voxel and its faces: its voxels and one
  // layer around are read first, a row at a time (large leaves: most of
  // their cost was the per-voxel lookup). Others read only their sides.
  const std::int32_t B = s + 2;
  const bool blocked = ls.n == 2 && s >= 4;
  thread_local std::vector<Label> block;
  if (blocked) {
    block.resize(static_cast<std::size_t>(B) * static_cast<std::size_t>(B) * static_cast<std::size_t>(B));
    for (std::int32_t z = -1; z <= s; ++z)
      for (std::int32_t y = -1; y <= s; ++y)
        g.row({A[0] - 1, A[1] + y, A[2] + z}, B, block.data() + static_cast<std::size_t>(B) * static_cast<std::size_t>(y + 1 + B * (z + 1)));
  }
  auto at = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
    return blocked ? block[static_cast<std::size_t>(x + 1 + B * (y + 1 + B * (z + 1)))] : g.at({A[0] + x, A[1] + y, A[2] + z});
  };
  // A uniform leaf's side against a uniform neighbouring cube of its size and
  // label holds no image face: it is not scanned (most uniform leaves have no
  // image face at all, and scanning their sides was most of their cost).
  const std::int32_t root = std::int32_t(1) << t.root_level;
  auto side_agrees = [&](int a, std::int32_t k) {
    if (ls.n != 1) return false;
    Point<3> q = A;
    q[a] += k == 0 ? -s : s;
    if (q[a] < 0 || q[a] + s > root) return false;
    const LabelSet o = pyramid.query(q, t.levels[i]);
    return o.n == 1 && o.a == ls.a;
  };
  // The image faces (all, for the disk test) and per label pair (keyed by
  // pair_key), in per-thread storage: a map of vectors was a dozen heap
  // allocations per leaf.
  thread_local std::vector<std::array<std::int64_t, 4>> all;
  thread_local std::vector<std::pair<PairType, std::array<std::int64_t, 4>>> image_pairs;
  all.clear();
  image_pairs.clear();
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    for (std::int32_t k = 0; k <= s; ++k) {
      if (ls.n == 1 && k > 0 && k < s) continue;  // no interior boundary in a uniform leaf
      if ((k == 0 || k == s) && side_agrees(a, k)) continue;
      for (std::int32_t v = 0; v < s; ++v)
        for (std::int32_t u = 0; u < s; ++u) {
          std::array<std::int32_t, 3> lo{}, hi{};
          lo[a] = k - 1, hi[a] = k;
          lo[b] = hi[b] = u;
          lo[c] = hi[c] = v;
          const Label l0 = at(lo[0], lo[1], lo[2]), l1 = at(hi[0], hi[1], hi[2]);
          if (l0 == l1) continue;
          std::array<std::int64_t, 4> q{};
          std::array<std::int32_t, 3> p{};
          p[a] = k;
          const int db[4] = {0, 1, 1, 0}, dc[4] = {0, 0, 1, 1};
          for (int j = 0; j < 4; ++j) {
            p[b] = u + db[j];
            p[c] = v + dc[j];
            q[static_cast<std::size_t>(j)] = vid(p[0], p[1], p[2]);
          }
          if (!voxels_known) all.push_back(q);
          image_pairs.push_back({pair_key(l0, l1), q});
        }
    }
  }
  if (image_pairs.empty()) return true;
  if (!voxels_known && !disk_test(all).disk) {
    ++manifold;
    return false;
  }
  // Each material of a two-material leaf: one component, χ = 1.
  if (ls.n == 2 && !voxels_known) {
    // The leaf's voxels of label a, in a grid padded by one empty layer (no
    // bounds tests below); the others are b.
    const std::int32_t P = s + 2;
    const std::int32_t PP = P * P;
    thread_local std::vector<std::uint8_t> is_a, mask;
    thread_local std::vector<std::int32_t> stack;
    is_a.assign(static_cast<std::size_t>(PP) * static_cast<std::size_t>(P), 0);
    for (std::int32_t z = 0; z < s; ++z)
      for (std::int32_t y = 0; y < s; ++y)
        for (std::int32_t x = 0; x < s; ++x)
          is_a[static_cast<std::size_t>(x + 1 + P * (y + 1) + PP * (z + 1))] = at(x, y, z) == ls.a;
    std::int32_t nbr[26];
    {
      int m = 0;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if (dx || dy || dz) nbr[m++] = dx + P * dy + PP * dz;
    }
    mask.resize(is_a.size());
    for (Label L : {ls.a, ls.b}) {
      // mask: 0 outside the leaf or not L, 1 L, 2 reached.
      std::size_t count = 0;
      std::int32_t first = -1;
      std::fill(mask.begin(), mask.end(), std::uint8_t(0));
      for (std::int32_t z = 1; z <= s; ++z)
        for (std::int32_t y = 1; y <= s; ++y)
          for (std::int32_t x = 1; x <= s; ++x) {
            const std::int32_t k = x + P * y + PP * z;
            if ((is_a[static_cast<std::size_t>(k)] != 0) == (L == ls.a)) {
              mask[static_cast<std::size_t>(k)] = 1, ++count;
              if (first < 0) first = k;
            }
          }
      // One 26-connected component: a flood fill from one voxel reaches all.
      // (It replaced a union-find over every voxel's 26 neighbours, most of a
      // large leaf's cost: liver, 28 M cycles per two-material leaf of 32.)
      stack.assign(1, first);
      mask[static_cast<std::size_t>(first)] = 2;
      std::size_t reached = 1;
      while (!stack.empty()) {
        const std::int32_t k0 = stack.back();
        stack.pop_back();
        for (const std::int32_t d : nbr) {
          auto& c = mask[static_cast<std::size_t>(k0 + d)];
          if (c == 1) c = 2, ++reached, stack.push_back(k0 + d);
        }
      }
      if (reached != count) {
        ++local_topology;
        return false;
      }
      // χ of the closed union from the 2x2x2 configuration at every lattice
      // point (x, y, z): the voxels x-1..x (padded x..x+1) along each axis.
      std::int64_t chi8 = 0;
      for (std::int32_t z = 0; z <= s; ++z)
        for (std::int32_t y = 0; y <= s; ++y)
          for (std::int32_t x = 0; x <= s; ++x) {
            const std::uint8_t* m = mask.data() + (x + P * y + PP * z);
            const int config = (m[0] != 0) | (m[1] != 0) << 1 | (m[P] != 0) << 2 | (m[P + 1] != 0) << 3 | (m[PP] != 0) << 4 |
                               (m[PP + 1] != 0) << 5 | (m[PP + P] != 0) << 6 | (m[PP + P + 1] != 0) << 7;
            chi8 += kEulerContribution8[config];
          }
      const std::int64_t chi = chi8 / 8;
      if (chi != 1) {
        ++local_topology;
        return false;
      }
    }
  }
  if (voxels_ok) *voxels_ok = 1;  // the conditions above hold for good
  // Interfaces per label pair: image voxel faces in the closed leaf against the
  // coarse triangles in it (the fan over the cycle and the face sectors).
  thread_local std::vector<std::pair<PairType, std::array<std::int64_t, 3>>> coarse_pairs;
  coarse_pairs.clear();
  auto pack = [](const Lattice<3>& p) {
    return static_cast<std::int64_t>(p[0]) | static_cast<std::int64_t>(p[1]) << 21 | static_cast<std::int64_t>(p[2]) << 42;
  };
  const Lattice<3> C{2 * A[0] + s, 2 * A[1] + s, 2 * A[2] + s};
  for (const auto& sc : sectors)
    if (sc.label != sc.other) coarse_pairs.push_back({pair_key(sc.label, sc.other), {pack(sc.centre), pack(sc.v), pack(sc.w)}});
  if (ls.n == 2)
    for (const auto& [ea, eb] : cycle)  // the interface: the cone from the centre over the cycle
      coarse_pairs.push_back({pair_key(ls.a, ls.b), {pack(C), pack(ea), pack(eb)}});
  // Grouped by label pair, pairs ascending (the order within a pair does not
  // change its invariants).
  auto by_pair = [](const auto& x, const auto& y) { return x.first < y.first; };
  std::sort(image_pairs.begin(), image_pairs.end(), by_pair);
  std::sort(coarse_pairs.begin(), coarse_pairs.end(), by_pair);
  // The same label pairs on both sides, each pair's cells numbered as its
  // group. With one label pair its faces are all the image faces, one disk
  // (the test above, now or in an earlier round): one component, χ = 1, not
  // counted.
  const bool several = image_pairs.front().first != image_pairs.back().first;
  std::vector<GroupedCell<4>> iq;
  std::vector<GroupedCell<3>> ct;
  std::int32_t gi = -1;
  std::size_t jc = 0;
  for (std::size_t k = 0; k < image_pairs.size(); ++k) {
    const PairType key = image_pairs[k].first;
    if (k == 0 || key != image_pairs[k - 1].first) {
      ++gi;
      if (jc == coarse_pairs.size() || coarse_pairs[jc].first != key) {
        ++local_topology;
        return false;
      }
      for (; jc < coarse_pairs.size() && coarse_pairs[jc].first == key; ++jc) ct.push_back({gi, coarse_pairs[jc].second});
    }
    if (several) iq.push_back({gi, image_pairs[k].second});
  }
  ++gi;  // the number of pairs
  if (jc != coarse_pairs.size()) {
    ++local_topology;
    return false;
  }
  const auto ii = several ? detail::complex_invariants<4>(std::move(iq), gi)
                          : std::vector<ComplexInvariants>{ComplexInvariants{{1}}};
  const auto ci = detail::complex_invariants<3>(std::move(ct), gi);
  for (std::int32_t k = 0; k < gi; ++k)
    if (!(ii[static_cast<std::size_t>(k)] == ci[static_cast<std::size_t>(k)])) {
      ++local_topology;
      return false;
    }
  return true;
}

// One connected region per material on the leaf's surface, separated by a
// single simple cycle.
bool surface_cycle_ok(const std::vector<Sector>& sec, const LabelSet& ls, std::vector<std::pair<Lattice<3>, Lattice<3>>>* cycle_out) {
  if (ls.n != 2) return true;
  bool has_a = false, has_b = false;
  for (const auto& t : sec) has_a |= t.label == ls.a, has_b |= t.label == ls.b;
  if (!has_a || !has_b) return false;
  bool closed = false;
  const auto edges = sector_edges(sec, &closed);
  if (!closed) return false;
  thread_local UF uf(0), cu(0);
  uf.reset(sec.size());
  std::vector<std::pair<Lattice<3>, Lattice<3>>> cycle;
  thread_local std::vector<std::uint64_t> ends, vs;  // the cycle's vertices by ordered_key
  ends.clear(), vs.clear();
  for (const auto& e : edges) {
    if (sec[static_cast<std::size_t>(e.s0)].label == sec[static_cast<std::size_t>(e.s1)].label) {
      uf.unite(e.s0, e.s1);
    } else {
      cycle.emplace_back(e.a, e.b);
      ends.push_back(octree::ordered_key(e.a));
      ends.push_back(octree::ordered_key(e.b));
    }
  }
  int root_a = -1, root_b = -1;
  for (std::size_t k = 0; k < sec.size(); ++k) {
    const int r = uf.find(static_cast<int>(k));
    int& root = sec[k].label == ls.a ? root_a : root_b;
    if (root < 0) root = r;
    else if (root != r) return false;
  }
  // Every cycle vertex in exactly two cycle edges, and the cycle connected.
  std::sort(ends.begin(), ends.end());
  for (std::size_t i = 0; i < ends.size();) {
    std::size_t j = i;
    while (j < ends.size() && ends[j] == ends[i]) ++j;
    if (j - i != 2) return false;
    vs.push_back(ends[i]);
    i = j;
  }
  cu.reset(vs.size());
  auto id = [&](const Lattice<3>& v) {
    return static_cast<int>(std::lower_bound(vs.begin(), vs.end(), octree::ordered_key(v)) - vs.begin());
  };
  for (const auto& [x, y] : cycle) cu.unite(id(x), id(y));
  for (std::size_t k = 1; k < vs.size(); ++k)
    if (cu.find(static_cast<int>(k)) != cu.find(0)) return false;
  if (cycle_out) *cycle_out = std::move(cycle);
  return true;
}

}  // namespace

std::uint64_t element_key(int axis, const Point<3>& anchor, std::int32_t size) {
  // 20 bits per coordinate (root <= 2^20), 2 bits axis, size as its level (5 bits).
  int level = 0;
  while ((1 << level) < size) ++level;
  return (static_cast<std::uint64_t>(anchor[0]) | static_cast<std::uint64_t>(anchor[1]) << 20 |
          static_cast<std::uint64_t>(anchor[2]) << 40) * 4 * 32 +
         static_cast<std::uint64_t>(axis) * 32 + static_cast<std::uint64_t>(level);
}

std::size_t Analysis::splits() const {
  std::size_t n = 0;
  for (char c : split) n += c != 0;
  return n;
}

FaceFan face_fan(const MinFace<3>& f, const FaceInfo& info) {
  FaceFan fan;
  const int a = f.axis, b = (a + 1) % 3, c = (a + 2) % 3;
  const std::int32_t s = f.size;
  Lattice<3> o{2 * f.anchor[0], 2 * f.anchor[1], 2 * f.anchor[2]};
  auto at = [&](std::int32_t db, std::int32_t dc) {  // offsets in half voxels
    Lattice<3> p = o;
    p[b] += db;
    p[c] += dc;
    return p;
  };
  fan.centre = at(s, s);
  const std::int32_t cs[4][2] = {{0, 0}, {2 * s, 0}, {2 * s, 2 * s}, {0, 2 * s}};
  for (int k = 0; k < 4; ++k) {
    fan.ring.push_back(at(cs[k][0], cs[k][1]));
    fan.sector.push_back(info.piece[k][0]);
    if (info.mid[k]) {
      const int n = (k + 1) % 4;
      fan.ring.push_back(at((cs[k][0] + cs[n][0]) / 2, (cs[k][1] + cs[n][1]) / 2));
      fan.sector.push_back(info.piece[k][1]);
    }
  }
  return fan;
}

FacePartition face_partition(const std::array<bool, 4>& mid, const std::array<std::array<PairType, 2>, 4>& piece) {
  FacePartition out;
  // Ring of pieces: piece j runs from perimeter vertex j to j+1.
  PerimeterArray<PairType> seq;
  for (int k = 0; k < 4; ++k) {
    seq.push_back(piece[static_cast<std::size_t>(k)][0]);
    if (mid[static_cast<std::size_t>(k)]) seq.push_back(piece[static_cast<std::size_t>(k)][1]);
  }
  const int m = static_cast<int>(seq.size());
  for (int j = 0; j < m; ++j)
    if (seq[static_cast<std::size_t>(j)] != seq[static_cast<std::size_t>((j + m - 1) % m)]) out.spokes.push_back(j);
  out.runs = out.spokes.empty() ? 1 : static_cast<int>(out.spokes.size());
  PerimeterArray<PairType> run_types;
  for (int j : out.spokes) run_types.push_back(seq[static_cast<std::size_t>(j)]);
  std::sort(run_types.begin(), run_types.end());
  out.ok = std::unique(run_types.begin(), run_types.end()) == run_types.end();
  return out;
}

std::vector<SectorEdge> sector_edges(const std::vector<Sector>& sec, bool* closed) {
  // Edges keyed by their ends' ordered keys: sorted as the points would be.
  struct E {
    std::uint64_t a, b;
    int s;
    bool operator<(const E& o) const { return a != o.a ? a < o.a : (b != o.b ? b < o.b : s < o.s); }
  };
  thread_local std::vector<E> es;
  es.clear();
  es.reserve(sec.size() * 3);
  auto add = [&](const Lattice<3>& x, const Lattice<3>& y, int k) {
    const std::uint64_t kx = octree::ordered_key(x), ky = octree::ordered_key(y);
    es.push_back(kx < ky ? E{kx, ky, k} : E{ky, kx, k});
  };
  for (std::size_t k = 0; k < sec.size(); ++k) {
    add(sec[k].centre, sec[k].v, static_cast<int>(k));
    add(sec[k].v, sec[k].w, static_cast<int>(k));
    add(sec[k].w, sec[k].centre, static_cast<int>(k));
  }
  std::sort(es.begin(), es.end());
  std::vector<SectorEdge> out;
  out.reserve(es.size() / 2);
  bool ok = true;
  for (std::size_t i = 0; i < es.size();) {
    std::size_t j = i + 1;
    while (j < es.size() && es[j].a == es[i].a && es[j].b == es[i].b) ++j;
    if (j - i == 2) out.push_back({octree::from_ordered_key(es[i].a), octree::from_ordered_key(es[i].b), es[i].s, es[i + 1].s});
    else ok = false;
    i = j;
  }
  if (closed) *closed = ok;
  return out;
}

namespace {
void append_sectors(const MinFace<3>& f, const FaceInfo& info, std::size_t leaf, std::vector<Sector>& out) {
  const bool above = f.above == static_cast<std::int64_t>(leaf);  // the leaf is on the face's positive side
  const FaceFan fan = face_fan(f, info);
  const std::size_t m = fan.ring.size();
  for (std::size_t k = 0; k < m; ++k) {
    const PairType ty = fan.sector[k];
    const Label mine = above ? pair_above(ty) : pair_below(ty);
    const Label other = above ? pair_below(ty) : pair_above(ty);
    out.push_back({fan.centre, fan.ring[k], fan.ring[(k + 1) % m], mine, other});
  }
}
}  // namespace

std::vector<Sector> leaf_sectors(const LinearTree<3>& t, const Analysis& an, std::size_t leaf) {
  (void)t;
  std::vector<Sector> out;
  for (std::int64_t j = an.leaf_face_offsets[leaf]; j < an.leaf_face_offsets[leaf + 1]; ++j) {
    const std::size_t fi = static_cast<std::size_t>(an.leaf_faces[static_cast<std::size_t>(j)]);
    append_sectors(an.faces[fi], an.face_info[fi], leaf, out);
  }
  return out;
}

namespace {
// The minimal faces on leaf i's surface, found by probing across each face.
void local_min_faces(const LinearTree<3>& t, std::size_t i, std::vector<MinFace<3>>& out) {
  out.clear();
  const Point<3> A = t.anchor(i);
  const std::int32_t s = t.leaf_size(i);
  const auto me = static_cast<std::int64_t>(i);
  for (int ax = 0; ax < 3; ++ax)
    for (int side = 0; side < 2; ++side) {
      Point<3> fa = A;
      fa[ax] += side * s;
      Point<3> probe = fa;
      if (!side) probe[ax] -= 1;
      const std::int64_t n = t.find_near_or_none(probe, i);
      if (n < 0 || t.leaf_size(static_cast<std::size_t>(n)) >= s) {
        out.push_back({ax, fa, s, static_cast<std::int32_t>(side ? me : n), static_cast<std::int32_t>(side ? n : me)});
        continue;
      }
      const int b = (ax + 1) % 3, c = (ax + 2) % 3;
      for (int q = 0; q < 4; ++q) {
        Point<3> sa = fa;
        sa[b] += (q & 1) * (s / 2);
        sa[c] += (q >> 1) * (s / 2);
        Point<3> pr = sa;
        if (!side) pr[ax] -= 1;
        const std::int64_t m = t.find_near_or_none(pr, i);
        out.push_back({ax, sa, s / 2, static_cast<std::int32_t>(side ? me : m), static_cast<std::int32_t>(side ? m : me)});
      }
    }
}
}  // namespace

void analyse_leaves(const LinearTree<3>& t, const RootedGrid<3>& g, const octree::LabelPyramid<3>& pyramid, const std::vector<LabelSet>& ls,
                    const std::vector<std::uint32_t>& leaves, std::vector<char>& split, SplitReasons& reasons,
                    std::vector<char>* voxels_ok) {
  std::atomic<std::int64_t> r_mat{0}, r_man{0}, r_int{0}, r_edge{0}, r_face{0}, r_cyc{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size(), 16), [&](const auto& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      const std::size_t i = leaves[k];
      if (t.levels[i] == 0) continue;
      if (ls[i].n >= 3) {
        ++r_mat;
        mark(split, static_cast<std::int64_t>(i));
        continue;
      }
      // Sides of faces as edges, from probes around their first unit segment.
      auto probe_side = [&](int axis, const Point<3>& lo, std::int32_t len) {
        MinEdge e;
        e.axis = axis;
        e.anchor = lo;
        e.length = len;
        const int b = (axis + 1) % 3, c = (axis + 2) % 3;
        const int qb[4] = {-1, 0, 0, -1}, qc[4] = {-1, -1, 0, 0};
        for (int q = 0; q < 4; ++q) {
          Point<3> p = lo;
          p[b] += qb[q];
          p[c] += qc[q];
          const std::int64_t n = t.find_near_or_none(p, i);
          e.around[q] = static_cast<std::int32_t>(n);
          if (n < 0) continue;
          const std::int32_t ns = t.leaf_size(static_cast<std::size_t>(n));
          if (ns < len) return std::make_pair(false, true);
          if (ns > len) e.full_in_all = false;
        }
        std::vector<char> dummy;
        std::atomic<std::int64_t> unused{0};
        return std::make_pair(true, analyse_edge(e, t, g, ls, dummy, unused).midpoint);
      };
      // Two faces of the leaf share each side: the first answer is kept.
      struct Known {
        int axis;
        Point<3> lo;
        std::int32_t len;
        std::pair<bool, bool> answer;
      };
      Known known[64];
      int n_known = 0;
      auto side = [&](int axis, const Point<3>& lo, std::int32_t len) {
        for (int q = 0; q < n_known; ++q)
          if (known[q].axis == axis && known[q].len == len && known[q].lo[0] == lo[0] && known[q].lo[1] == lo[1] &&
              known[q].lo[2] == lo[2])
            return known[q].answer;
        const auto answer = probe_side(axis, lo, len);
        if (n_known < 64) known[n_known++] = {axis, lo, len, answer};
        return answer;
      };
      thread_local std::vector<Sector> sectors;
      thread_local std::vector<MinFace<3>> faces;
      sectors.clear();
      local_min_faces(t, i, faces);
      bool faces_ok = true;
      for (const auto& f : faces) {
        const FaceInfo info = analyse_face(f, t, g, ls, side, split, r_face);
        if (!info.ok) faces_ok = false;
        append_sectors(f, info, i, sectors);
      }
      if (!faces_ok) continue;  // the failing face marked its leaves
      std::vector<std::pair<Lattice<3>, Lattice<3>>> cycle;
      if (ls[i].n == 2 && !surface_cycle_ok(sectors, ls[i], &cycle)) {
        ++r_cyc;
        mark(split, static_cast<std::int64_t>(i));
        continue;
      }
      if (!leaf_conditions(t, i, g, pyramid, ls[i], sectors, cycle, r_man, r_int, voxels_ok ? &(*voxels_ok)[i] : nullptr))
        mark(split, static_cast<std::int64_t>(i));
    }
  });
  reasons.materials += r_mat, reasons.manifold += r_man, reasons.interface_disk += r_int;
  reasons.edges += r_edge, reasons.faces += r_face, reasons.cycle += r_cyc;
}

std::vector<char> carry_voxel_flags(const LinearTree<3>& before, const std::vector<char>& flags, const LinearTree<3>& after) {
  std::vector<char> out(after.size(), 0);
  const std::vector<std::int64_t> kept = octree::kept_leaves(before, after);
  for (std::size_t j = 0; j < kept.size(); ++j)
    if (kept[j] >= 0) out[static_cast<std::size_t>(kept[j])] = flags[j];
  return out;
}

std::vector<LabelSet> carry_labels(const LinearTree<3>& before, const std::vector<LabelSet>& labels, const LinearTree<3>& after,
                                   const octree::LabelPyramid<3>& pyramid) {
  std::vector<LabelSet> out(after.size());
  std::vector<char> known(after.size(), 0);
  const std::vector<std::int64_t> kept = octree::kept_leaves(before, after);
  for (std::size_t j = 0; j < kept.size(); ++j)
    if (kept[j] >= 0) out[static_cast<std::size_t>(kept[j])] = labels[j], known[static_cast<std::size_t>(kept[j])] = 1;
  tbb::parallel_for(std::size_t(0), after.size(), [&](std::size_t i) {
    if (!known[i]) out[i] = pyramid.query(after.anchor(i), after.levels[i]);
  });
  return out;
}

namespace {

// The per-leaf face rows and the edge index, from an.faces and an.edges.
void index_elements(Analysis& an, std::size_t n) {
  an.leaf_face_offsets.assign(n + 1, 0);
  for (const auto& f : an.faces)
    for (std::int64_t l : {f.below, f.above})
      if (l >= 0) ++an.leaf_face_offsets[static_cast<std::size_t>(l) + 1];
  for (std::size_t i = 0; i < n; ++i) an.leaf_face_offsets[i + 1] += an.leaf_face_offsets[i];
  an.leaf_faces.resize(static_cast<std::size_t>(an.leaf_face_offsets[n]));
  {
    std::vector<std::int64_t> fill(an.leaf_face_offsets.begin(), an.leaf_face_offsets.end() - 1);
    for (std::size_t k = 0; k < an.faces.size(); ++k)
      for (std::int64_t l : {an.faces[k].below, an.faces[k].above})
        if (l >= 0) an.leaf_faces[static_cast<std::size_t>(fill[static_cast<std::size_t>(l)]++)] = static_cast<std::int32_t>(k);
  }
  an.edge_index = {};
  an.edge_index.reserve(an.edges.size());
  for (std::size_t k = 0; k < an.edges.size(); ++k) {
    bool added = false;
    an.edge_index.find_or_add(element_key(an.edges[k].axis, an.edges[k].anchor, an.edges[k].length), static_cast<std::int32_t>(k), added);
  }
}

// Leaf labels and the leaves of three or more materials marked.
void label_leaves(Analysis& an, const LinearTree<3>& t, const octree::LabelPyramid<3>& pyramid, std::atomic<std::int64_t>& r_mat) {
  const std::size_t n = t.size();
  an.leaf_labels.resize(n);
  an.split.assign(n, 0);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) { an.leaf_labels[i] = pyramid.query(t.anchor(i), t.levels[i]); });
  for (std::size_t i = 0; i < n; ++i)
    if (an.leaf_labels[i].n >= 3) an.split[i] = 1, ++r_mat;
}

// The edges' then the faces' analysis (a face reads its sides' edges): every
// one, or only those flagged in redo_edge / redo_face.
void analyse_elements(Analysis& an, const LinearTree<3>& t, const RootedGrid<3>& g, const std::vector<char>* redo_edge,
                      const std::vector<char>* redo_face, std::atomic<std::int64_t>& r_edge, std::atomic<std::int64_t>& r_face) {
  an.edge_info.resize(an.edges.size());
  tbb::parallel_for(std::size_t(0), an.edges.size(), [&](std::size_t k) {
    if (!redo_edge || (*redo_edge)[k]) an.edge_info[k] = analyse_edge(an.edges[k], t, g, an.leaf_labels, an.split, r_edge);
  });
  an.face_info.resize(an.faces.size());
  auto global_side = [&](int axis, const Point<3>& lo, std::int32_t len) {
    const std::int64_t e = an.find_edge(element_key(axis, lo, len));
    if (e < 0) return std::make_pair(false, true);
    return std::make_pair(true, an.edge_info[static_cast<std::size_t>(e)].midpoint);
  };
  tbb::parallel_for(std::size_t(0), an.faces.size(), [&](std::size_t k) {
    if (!redo_face || (*redo_face)[k]) an.face_info[k] = analyse_face(an.faces[k], t, g, an.leaf_labels, global_side, an.split, r_face);
  });
}

// Merges `extra` (sorted) into the sorted prefix of `items` (same order) in
// place, from the back; `info` moves along with `items`, the extra ones get
// default info, and `redo` (aligned with the result) flags them.
template <class T, class Info, class Less>
void merge_in(std::vector<T>& items, std::vector<Info>& info, std::vector<char>& redo, std::vector<T>& extra, Less less) {
  std::size_t i = items.size(), j = extra.size(), k = items.size() + extra.size();
  items.resize(k);
  info.resize(k);
  redo.resize(k);
  while (j > 0) {
    --k;
    if (i > 0 && less(extra[j - 1], items[i - 1])) {
      --i;
      items[k] = items[i], info[k] = info[i], redo[k] = redo[i];
    } else {
      --j;
      items[k] = extra[j], info[k] = Info{}, redo[k] = 1;
    }
  }
}

template <class T>
bool by_axis_anchor(const T& x, const T& y) {
  if (x.axis != y.axis) return x.axis < y.axis;
  return x.anchor < y.anchor;
}

}  // namespace

Analysis analyse(const LinearTree<3>& t, const RootedGrid<3>& g, const octree::LabelPyramid<3>& pyramid, bool check_leaves) {
  Analysis an;
  auto clock = [] { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); };
  const double t0 = clock();
  const std::size_t n = t.size();
  std::atomic<std::int64_t> r_mat{0}, r_man{0}, r_int{0}, r_edge{0}, r_face{0}, r_cyc{0};
  label_leaves(an, t, pyramid, r_mat);
  const double ta = clock();
  // Room for an eighth more faces and edges, for update_analysis: its merge
  // would otherwise grow each array by a copy, and a copy beside the original
  // was the refinement's peak. Pages past the end stay untouched.
  auto slack = [](std::size_t k) { return k + k / 8; };
  an.faces = minimal_faces(t);
  an.faces.reserve(slack(an.faces.size()));
  an.face_info.reserve(slack(an.faces.size()));
  const double tb = clock();
  an.edges = minimal_edges(t);
  an.edges.reserve(slack(an.edges.size()));
  an.edge_info.reserve(slack(an.edges.size()));
  const double tc = clock();
  index_elements(an, n);
  const double t1 = clock();
  if (std::getenv("HORD_DEBUG")) std::fprintf(stderr, "  skeleton: labels %.2f faces %.2f edges %.2f index %.2f\n", ta - t0, tb - ta, tc - tb, t1 - tc);
  analyse_elements(an, t, g, nullptr, nullptr, r_edge, r_face);
  const double t2 = clock();
  if (check_leaves) tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 16), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      if (t.levels[i] == 0 || an.leaf_labels[i].n >= 3) continue;
      const auto sectors = leaf_sectors(t, an, i);
      std::vector<std::pair<Lattice<3>, Lattice<3>>> cycle;
      if (an.leaf_labels[i].n == 2 && !surface_cycle_ok(sectors, an.leaf_labels[i], &cycle)) {
        ++r_cyc;
        mark(an.split, static_cast<std::int64_t>(i));
        continue;
      }
      if (!leaf_conditions(t, i, g, pyramid, an.leaf_labels[i], sectors, cycle, r_man, r_int)) mark(an.split, static_cast<std::int64_t>(i));
    }
  });
  an.reasons = {r_mat, r_man, r_int, r_edge, r_face, r_cyc};
  if (std::getenv("HORD_DEBUG")) std::fprintf(stderr, "  analyse: skeleton %.2fs, edges+faces %.2fs, leaves %.2fs\n", t1 - t0, t2 - t1, clock() - t2);
  return an;
}

Analysis update_analysis(const LinearTree<3>& before, Analysis&& an, const LinearTree<3>& t, const RootedGrid<3>& g,
                         const octree::LabelPyramid<3>& pyramid) {
  const std::size_t n = t.size();
  // Old leaf -> new leaf, or kGone when it was split since (trees only refine).
  constexpr std::int64_t kGone = -2;
  std::vector<std::int64_t> to_new = octree::kept_leaves(before, t);
  std::vector<char> is_new(n, 1);
  for (auto& j : to_new) {
    if (j >= 0) is_new[static_cast<std::size_t>(j)] = 0;
    else j = kGone;
  }
  // Leaves whose faces' and edges' analysis may change: the new ones and every
  // leaf touching one (an element's sides and its around leaves all touch it).
  std::vector<char> near(n, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      if (is_new[i]) octree::for_each_touching(t, i, [&](std::size_t k) { __atomic_store_n(&near[k], 1, __ATOMIC_RELAXED); });
  });
  std::vector<std::uint32_t> near_list;
  for (std::size_t i = 0; i < n; ++i)
    if (near[i]) near_list.push_back(static_cast<std::uint32_t>(i));
  auto remap = [&](std::int64_t l) { return l < 0 ? l : to_new[static_cast<std::size_t>(l)]; };
  auto fresh_leaf = [&](std::int64_t l) { return l >= 0 && is_new[static_cast<std::size_t>(l)]; };
  auto near_leaf = [&](std::int64_t l) { return l >= 0 && near[static_cast<std::size_t>(l)]; };
  // Faces: those between two old leaves (or an old leaf and the outside) stay,
  // renumbered, and keep their analysis unless a leaf beside them is near; the
  // others have a new leaf beside them and come from their owners, which touch it.
  std::vector<char> redo_face;
  {
    std::size_t m = 0;
    for (std::size_t k = 0; k < an.faces.size(); ++k) {
      MinFace<3> f = an.faces[k];
      f.below = static_cast<std::int32_t>(remap(f.below)), f.above = static_cast<std::int32_t>(remap(f.above));
      if (f.below == kGone || f.above == kGone) continue;
      an.faces[m] = f, an.face_info[m] = an.face_info[k];
      redo_face.push_back(near_leaf(f.below) || near_leaf(f.above));
      ++m;
    }
    an.faces.resize(m), an.face_info.resize(m);
    tbb::combinable<std::vector<MinFace<3>>> local;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, near_list.size(), 256), [&](const auto& r) {
      auto& out = local.local();
      std::vector<MinFace<3>> mine;
      for (std::size_t q = r.begin(); q != r.end(); ++q) {
        mine.clear();
        owned_min_faces(t, near_list[q], mine);
        for (const auto& f : mine)
          if (fresh_leaf(f.below) || fresh_leaf(f.above)) out.push_back(f);
      }
    });
    std::vector<MinFace<3>> extra = util::concatenate(local);
    std::sort(extra.begin(), extra.end(), by_axis_anchor<MinFace<3>>);
    merge_in(an.faces, an.face_info, redo_face, extra, by_axis_anchor<MinFace<3>>);
  }
  // Edges: those with only old leaves around stay, renumbered, with their
  // analysis (it reads only those leaves); the others come from their owners.
  std::vector<char> redo_edge;
  {
    std::size_t m = 0;
    for (std::size_t k = 0; k < an.edges.size(); ++k) {
      MinEdge e = an.edges[k];
      bool gone = false;
      for (auto& l : e.around) l = static_cast<std::int32_t>(remap(l)), gone |= l == kGone;
      if (gone) continue;
      an.edges[m] = e, an.edge_info[m] = an.edge_info[k];
      redo_edge.push_back(0);
      ++m;
    }
    an.edges.resize(m), an.edge_info.resize(m);
    tbb::combinable<std::vector<MinEdge>> local;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, near_list.size(), 256), [&](const auto& r) {
      auto& out = local.local();
      std::vector<MinEdge> mine;
      for (std::size_t q = r.begin(); q != r.end(); ++q) {
        mine.clear();
        owned_min_edges(t, near_list[q], mine);
        for (const auto& e : mine)
          if (std::any_of(e.around.begin(), e.around.end(), fresh_leaf)) out.push_back(e);
      }
    });
    std::vector<MinEdge> extra = util::concatenate(local);
    std::sort(extra.begin(), extra.end(), by_axis_anchor<MinEdge>);
    merge_in(an.edges, an.edge_info, redo_edge, extra, by_axis_anchor<MinEdge>);
  }
  std::atomic<std::int64_t> r_mat{0}, r_edge{0}, r_face{0};
  label_leaves(an, t, pyramid, r_mat);
  index_elements(an, n);
  analyse_elements(an, t, g, &redo_edge, &redo_face, r_edge, r_face);
  // A kept face that failed marks its leaves again, as analyse_face does.
  for (std::size_t k = 0; k < an.faces.size(); ++k) {
    if (redo_face[k] || an.face_info[k].ok) continue;
    ++r_face;
    mark_face_leaves(an.faces[k], t, an.split);
  }
  an.reasons = {r_mat, 0, 0, r_edge, r_face, 0};
  return an;
}

}  // namespace hord::surface
