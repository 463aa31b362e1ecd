#include "decimate/single_manifold.hpp"

#include <algorithm>

#include "surface/disk_test.hpp"

namespace hord::decimate {

void LeafMemberships::setup(const State& s, const octree::LinearTree<3>& T) {
  lists_.init(s.pts.size());
  std::vector<std::int32_t> ls;
  for (std::size_t v = 0; v < s.pts.size(); ++v) {
    const auto& p = s.pts[v];
    std::int32_t lo[3], n[3];
    for (int a = 0; a < 3; ++a) {
      // Voxels whose closed cube contains the half-voxel lattice point.
      if (p[a] % 2 == 0) lo[a] = p[a] / 2 - 1, n[a] = 2;
      else lo[a] = (p[a] - 1) / 2, n[a] = 1;
    }
    ls.clear();
    for (int z = 0; z < n[2]; ++z)
      for (int y = 0; y < n[1]; ++y)
        for (int x = 0; x < n[0]; ++x) {
          const octree::Point<3> q{lo[0] + x, lo[1] + y, lo[2] + z};
          const auto leaf = T.find_or_none(q);
          if (leaf >= 0) ls.push_back(static_cast<std::int32_t>(leaf));
        }
    sort_unique(ls);
    for (auto l : ls) lists_.add(v, l);
  }
}

void LeafMemberships::union_of(std::int32_t a, std::int32_t b, std::vector<std::int32_t>& out) const {
  out.assign(lists_.begin(static_cast<std::size_t>(a)), lists_.end(static_cast<std::size_t>(a)));
  out.insert(out.end(), lists_.begin(static_cast<std::size_t>(b)), lists_.end(static_cast<std::size_t>(b)));
  sort_unique(out);
}

void LeafMemberships::assign(std::int32_t v, const std::vector<std::int32_t>& leaves) {
  lists_.clear(static_cast<std::size_t>(v));
  for (auto l : leaves) lists_.add(static_cast<std::size_t>(v), l);
}

namespace {

// The labels of the union's bounding box grown by one voxel, and which of its
// voxels are in the union: one read per voxel instead of two per face.
struct LocalBlock {
  octree::Point<3> lo{};  // voxel of local index 0
  std::array<std::int32_t, 3> n{};
  std::vector<Label> lab;
  std::vector<char> in;
  std::size_t index(const octree::Point<3>& p) const {
    return static_cast<std::size_t>(p[0] - lo[0]) +
           static_cast<std::size_t>(n[0]) * (static_cast<std::size_t>(p[1] - lo[1]) + static_cast<std::size_t>(n[1]) * static_cast<std::size_t>(p[2] - lo[2]));
  }
};

bool build_block(const octree::LinearTree<3>& T, const octree::RootedGrid<3>& R, const std::vector<std::int32_t>& leaves,
                 LocalBlock& B) {
  octree::Point<3> lo{}, hi{};
  bool first = true;
  for (auto l : leaves) {
    const auto a = T.anchor(static_cast<std::size_t>(l));
    const std::int32_t sz = T.leaf_size(static_cast<std::size_t>(l));
    for (int k = 0; k < 3; ++k) {
      lo[k] = first ? a[k] : std::min(lo[k], a[k]);
      hi[k] = first ? a[k] + sz : std::max(hi[k], a[k] + sz);
    }
    first = false;
  }
  std::int64_t volume = 1;
  for (int k = 0; k < 3; ++k) {
    B.lo[k] = lo[k] - 1;
    B.n[k] = hi[k] - lo[k] + 2;
    volume *= B.n[k];
  }
  if (volume > (std::int64_t(1) << 18)) return false;
  B.lab.resize(static_cast<std::size_t>(volume));
  B.in.assign(static_cast<std::size_t>(volume), 0);
  std::size_t i = 0;
  for (std::int32_t z = 0; z < B.n[2]; ++z)
    for (std::int32_t y = 0; y < B.n[1]; ++y)
      for (std::int32_t x = 0; x < B.n[0]; ++x) B.lab[i++] = R.at({B.lo[0] + x, B.lo[1] + y, B.lo[2] + z});
  for (auto l : leaves) {
    const auto a = T.anchor(static_cast<std::size_t>(l));
    const std::int32_t sz = T.leaf_size(static_cast<std::size_t>(l));
    for (std::int32_t z = 0; z < sz; ++z)
      for (std::int32_t y = 0; y < sz; ++y)
        for (std::int32_t x = 0; x < sz; ++x) B.in[B.index({a[0] + x, a[1] + y, a[2] + z})] = 1;
  }
  return true;
}

}  // namespace

bool single_manifold(const octree::LinearTree<3>& T, const octree::RootedGrid<3>& R, const std::vector<std::int32_t>& leaves,
                     const std::vector<std::int32_t>& mats, Label background) {
  auto label = [&](std::int32_t m) { return m == kOutside ? static_cast<std::int32_t>(background) : m; };
  std::int64_t volume = 0;
  for (auto l : leaves) volume += std::int64_t(1) << (3 * T.levels[static_cast<std::size_t>(l)]);
  if (volume > 32768) return false;  // too big to test cheaply: refuse, conservatively
  thread_local LocalBlock B;
  if (!build_block(T, R, leaves, B)) return false;  // scattered leaves: refuse, conservatively
  // Global lattice point ids (root-local voxel corners).
  const std::int64_t side = std::int64_t(T.root_size()) + 1;
  auto pid = [&](const octree::Point<3>& p) { return p[0] + side * (p[1] + side * static_cast<std::int64_t>(p[2])); };
  const std::int32_t n0 = B.n[0], n1 = B.n[1];
  const std::int64_t stride[3] = {1, n0, static_cast<std::int64_t>(n0) * n1};
  if (mats.size() == 2) {
    // Voxel faces between A and B with a voxel of the union on one side.
    const std::int32_t A = label(mats[0]), Bl = label(mats[1]);
    thread_local std::vector<std::array<std::int64_t, 4>> quads;
    quads.clear();
    for (std::int32_t z = 1; z + 1 < B.n[2]; ++z)
      for (std::int32_t y = 1; y + 1 < B.n[1]; ++y)
        for (std::int32_t x = 1; x + 1 < B.n[0]; ++x) {
          const std::size_t i = static_cast<std::size_t>(x + static_cast<std::int64_t>(n0) * (y + static_cast<std::int64_t>(n1) * z));
          if (!B.in[i]) continue;
          const std::int32_t here = B.lab[i];
          for (int ax = 0; ax < 3; ++ax)
            for (int up = 0; up < 2; ++up) {
              const std::size_t j = up ? i + static_cast<std::size_t>(stride[ax]) : i - static_cast<std::size_t>(stride[ax]);
              if (up && B.in[j]) continue;  // that face is the lower face of the next voxel
              const std::int32_t there = B.lab[j];
              if (!((here == A && there == Bl) || (here == Bl && there == A))) continue;
              // The face's plane: the lower corner of the voxel above it.
              octree::Point<3> hi{B.lo[0] + x, B.lo[1] + y, B.lo[2] + z};
              if (up) hi[ax] += 1;
              const int b = (ax + 1) % 3, c = (ax + 2) % 3;
              std::array<std::int64_t, 4> q{};
              const int db[4] = {0, 1, 1, 0}, dc[4] = {0, 0, 1, 1};
              for (int k = 0; k < 4; ++k) {
                octree::Point<3> p = hi;
                p[b] += db[k];
                p[c] += dc[k];
                q[static_cast<std::size_t>(k)] = pid(p);
              }
              quads.push_back(q);
            }
        }
    sort_unique(quads);
    return surface::disk_test(quads).disk;
  }
  // Junction: voxel edges whose four voxels hold exactly the three labels,
  // with a voxel of the union among them.
  std::array<std::int32_t, 3> want{};
  for (std::size_t k = 0; k < 3; ++k) want[k] = label(mats[k]);
  std::sort(want.begin(), want.end());
  thread_local std::vector<std::array<std::int64_t, 2>> segs;
  segs.clear();
  for (std::int32_t z = 1; z + 1 < B.n[2]; ++z)
    for (std::int32_t y = 1; y + 1 < B.n[1]; ++y)
      for (std::int32_t x = 1; x + 1 < B.n[0]; ++x) {
        const std::size_t i = static_cast<std::size_t>(x + static_cast<std::int64_t>(n0) * (y + static_cast<std::int64_t>(n1) * z));
        if (!B.in[i]) continue;
        for (int ax = 0; ax < 3; ++ax) {
          const int b = (ax + 1) % 3, c = (ax + 2) % 3;
          // The four edges of this voxel along ax, at its corners (db, dc) in (b, c).
          for (int db = 0; db < 2; ++db)
            for (int dc = 0; dc < 2; ++dc) {
              // The edge's four voxels: this one shifted by -{0,1} along b and c, relative to the corner.
              const std::int64_t ob = db, oc = dc;  // corner offset from this voxel's low corner
              std::int32_t ls[4];
              bool mine = true;  // this voxel is the first union voxel around the edge
              int idx = 0;
              const std::size_t self = i;
              for (int qc = 0; qc < 2; ++qc)
                for (int qb = 0; qb < 2; ++qb) {
                  // Voxel at corner - 1 + (qb, qc) in (b, c).
                  const std::int64_t sb = ob - 1 + qb, sc = oc - 1 + qc;
                  const std::size_t j = static_cast<std::size_t>(static_cast<std::int64_t>(i) + sb * stride[b] + sc * stride[c]);
                  if (j < self && B.in[j]) mine = false;
                  ls[idx++] = B.lab[j];
                }
              if (!mine) continue;
              std::sort(ls, ls + 4);
              const std::int32_t* e = std::unique(ls, ls + 4);
              if (e - ls != 3 || ls[0] != want[0] || ls[1] != want[1] || ls[2] != want[2]) continue;
              octree::Point<3> p{B.lo[0] + x, B.lo[1] + y, B.lo[2] + z};
              p[b] += db;
              p[c] += dc;
              octree::Point<3> q = p;
              q[ax] += 1;
              segs.push_back({pid(p), pid(q)});
            }
        }
      }
  sort_unique(segs);
  return surface::arc_test(segs).disk;
}

}  // namespace hord::decimate
