#include "decimate/single_manifold.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>

#include "surface/disk_test.hpp"

namespace hord::decimate {

void LeafMemberships::setup(const State& s, const octree::LinearTree<3>& T) {
  lists_.init(s.pts.size());
  // The leaves of each vertex found in parallel, a chunk of vertices at a
  // time (up to eight leaves each: the voxels whose closed cube holds the
  // point), then listed in vertex order: the same lists as one loop, without
  // a whole copy of them.
  constexpr std::size_t kChunk = 65536;
  std::vector<std::array<std::int32_t, 8>> found(std::min(kChunk, s.pts.size()));
  std::vector<std::uint8_t> count(found.size());
  for (std::size_t first = 0; first < s.pts.size(); first += kChunk) {
    const std::size_t last = std::min(s.pts.size(), first + kChunk);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(first, last, 1024), [&](const auto& r) {
      for (std::size_t v = r.begin(); v != r.end(); ++v) {
        const auto& p = s.pts[v];
        std::int32_t lo[3], n[3];
        for (int a = 0; a < 3; ++a) {
          // Voxels whose closed cube contains the half-voxel lattice point.
          if (p[a] % 2 == 0) lo[a] = p[a] / 2 - 1, n[a] = 2;
          else lo[a] = (p[a] - 1) / 2, n[a] = 1;
        }
        auto& ls = found[v - first];
        std::uint8_t k = 0;
        for (int z = 0; z < n[2]; ++z)
          for (int y = 0; y < n[1]; ++y)
            for (int x = 0; x < n[0]; ++x) {
              const octree::Point<3> q{lo[0] + x, lo[1] + y, lo[2] + z};
              const auto leaf = T.find_or_none(q);
              if (leaf >= 0) ls[k++] = static_cast<std::int32_t>(leaf);
            }
        std::sort(ls.begin(), ls.begin() + k);
        count[v - first] = static_cast<std::uint8_t>(std::unique(ls.begin(), ls.begin() + k) - ls.begin());
      }
    });
    for (std::size_t v = first; v < last; ++v)
      for (std::uint8_t k = 0; k < count[v - first]; ++k) lists_.add(v, found[v - first][k]);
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
    for (std::int32_t y = 0; y < B.n[1]; ++y, i += static_cast<std::size_t>(B.n[0]))
      R.row({B.lo[0], B.lo[1] + y, B.lo[2] + z}, B.n[0], B.lab.data() + i);
  for (auto l : leaves) {
    const auto a = T.anchor(static_cast<std::size_t>(l));
    const std::int32_t sz = T.leaf_size(static_cast<std::size_t>(l));
    for (std::int32_t z = 0; z < sz; ++z)
      for (std::int32_t y = 0; y < sz; ++y)
        for (std::int32_t x = 0; x < sz; ++x) B.in[B.index({a[0] + x, a[1] + y, a[2] + z})] = 1;
  }
  return true;
}


// The link of a lattice vertex in a set of voxel faces, by the 12 faces around
// it: bit 4a + q is the face normal to axis a in quadrant q = (b < 0) + 2 (c < 0)
// of the plane (b, c) = (a + 1, a + 2). The face joins the link nodes
// (direction) 2b + (b < 0) and 2c + (c < 0). A vertex is manifold when every
// node has at most two link edges and the link edges are connected (one path:
// on the boundary; one cycle: inside).
struct VertexLink {
  bool manifold = false, boundary = false;
  std::uint8_t edges = 0;  // lattice edges at the vertex with a face (link nodes used)
};
const std::array<VertexLink, 4096>& vertex_links() {
  static const std::array<VertexLink, 4096> table = [] {
    std::array<VertexLink, 4096> t{};
    for (int m = 1; m < 4096; ++m) {
      int deg[6] = {0, 0, 0, 0, 0, 0}, parent[6] = {0, 1, 2, 3, 4, 5};
      auto find = [&](int x) {
        while (parent[x] != x) x = parent[x];
        return x;
      };
      for (int bit = 0; bit < 12; ++bit) {
        if (!(m >> bit & 1)) continue;
        const int a = bit / 4, q = bit % 4, b = (a + 1) % 3, c = (a + 2) % 3;
        const int u = 2 * b + (q & 1), v = 2 * c + (q >> 1);
        ++deg[u], ++deg[v];
        parent[find(u)] = find(v);
      }
      VertexLink& L = t[static_cast<std::size_t>(m)];
      int root = -1, ends = 0;
      bool ok = true;
      for (int n = 0; n < 6; ++n) {
        if (!deg[n]) continue;
        ++L.edges;
        ok &= deg[n] <= 2;
        ends += deg[n] == 1;
        if (root < 0) root = find(n);
        ok &= find(n) == root;
      }
      L.manifold = ok;
      L.boundary = ok && ends > 0;
    }
    return t;
  }();
  return table;
}

// Is the interface between labels A and Bl inside the union (its voxel faces
// with a union voxel on one side) one disk? On the block's lattice: every
// vertex manifold (vertex_links), the faces connected, some boundary, and
// V - E + F = 1 (a connected compact surface with boundary and Euler
// characteristic 1 is a disk).
bool interface_is_disk(const LocalBlock& B, std::int32_t A, std::int32_t Bl) {
  const std::int32_t n0 = B.n[0], n1 = B.n[1], n2 = B.n[2];
  // Corners of the block's voxels: (n0 + 1) x (n1 + 1) x (n2 + 1).
  const std::int64_t c0 = n0 + 1, c1 = n1 + 1;
  const std::size_t corners = static_cast<std::size_t>(c0 * c1 * (n2 + 1));
  thread_local std::vector<std::uint16_t> mask;
  thread_local std::vector<std::int32_t> parent;
  thread_local std::vector<std::int32_t> used;
  mask.assign(corners, 0);
  used.clear();
  std::int64_t faces = 0;
  const std::int64_t stride[3] = {1, n0, static_cast<std::int64_t>(n0) * n1};
  const std::int64_t cstride[3] = {1, c0, c0 * c1};
  auto corner = [&](std::int32_t x, std::int32_t y, std::int32_t z) { return static_cast<std::size_t>(x + c0 * (y + c1 * static_cast<std::int64_t>(z))); };
  for (std::int32_t z = 1; z + 1 < n2; ++z)
    for (std::int32_t y = 1; y + 1 < n1; ++y)
      for (std::int32_t x = 1; x + 1 < n0; ++x) {
        const std::size_t i = static_cast<std::size_t>(x + static_cast<std::int64_t>(n0) * (y + static_cast<std::int64_t>(n1) * z));
        if (!B.in[i]) continue;
        const std::int32_t here = B.lab[i];
        if (here != A && here != Bl) continue;
        const std::int32_t want = here == A ? Bl : A;
        for (int ax = 0; ax < 3; ++ax)
          for (int up = 0; up < 2; ++up) {
            const std::size_t j = up ? i + static_cast<std::size_t>(stride[ax]) : i - static_cast<std::size_t>(stride[ax]);
            if (up && B.in[j]) continue;  // that face is the lower face of the next voxel
            if (B.lab[j] != want) continue;
            // The face's low corner, and its four corners' quadrants.
            std::int32_t p[3] = {x, y, z};
            if (up) p[ax] += 1;
            const int b = (ax + 1) % 3, c = (ax + 2) % 3;
            const std::size_t lo = corner(p[0], p[1], p[2]);
            const std::size_t sb = static_cast<std::size_t>(cstride[b]), sc = static_cast<std::size_t>(cstride[c]);
            const int base = 4 * ax;
            mask[lo] |= static_cast<std::uint16_t>(1u << (base + 0));            // the face is at +b, +c of its low corner
            mask[lo + sb] |= static_cast<std::uint16_t>(1u << (base + 1));       // at -b, +c
            mask[lo + sc] |= static_cast<std::uint16_t>(1u << (base + 2));       // at +b, -c
            mask[lo + sb + sc] |= static_cast<std::uint16_t>(1u << (base + 3));  // at -b, -c
            used.push_back(static_cast<std::int32_t>(lo));
            used.push_back(static_cast<std::int32_t>(ax));
            ++faces;
          }
      }
  if (faces == 0) return false;
  const auto& links = vertex_links();
  // Vertices: each manifold; count them and their edges (each edge is seen
  // from both ends).
  std::int64_t vertices = 0, edge_ends = 0;
  bool boundary = false;
  for (std::size_t k = 0; k + 1 < used.size(); k += 2) {
    const std::size_t lo = static_cast<std::size_t>(used[k]);
    const int ax = used[k + 1], b = (ax + 1) % 3, c = (ax + 2) % 3;
    const std::size_t sb = static_cast<std::size_t>(cstride[b]), sc = static_cast<std::size_t>(cstride[c]);
    for (std::size_t v : {lo, lo + sb, lo + sc, lo + sb + sc}) {
      const std::uint16_t m = mask[v];
      if (m & 0x8000u) continue;  // counted
      const VertexLink& L = links[m & 0xfffu];
      if (!L.manifold) return false;
      boundary |= L.boundary;
      ++vertices;
      edge_ends += L.edges;
      mask[v] = static_cast<std::uint16_t>(m | 0x8000u);
    }
  }
  if (!boundary) return false;  // closed (also excluded by the count below: no closed surface in space has χ = 1)
  if (vertices - edge_ends / 2 + faces != 1) return false;
  // Connected: union-find over the vertices, through the faces' sides.
  parent.resize(corners);
  for (std::size_t k = 0; k + 1 < used.size(); k += 2) {
    const std::size_t lo = static_cast<std::size_t>(used[k]);
    const int ax = used[k + 1], b = (ax + 1) % 3, c = (ax + 2) % 3;
    const std::size_t sb = static_cast<std::size_t>(cstride[b]), sc = static_cast<std::size_t>(cstride[c]);
    for (std::size_t v : {lo, lo + sb, lo + sc, lo + sb + sc}) parent[v] = static_cast<std::int32_t>(v);
  }
  auto find = [&](std::size_t x) {
    while (static_cast<std::size_t>(parent[x]) != x) {
      parent[x] = parent[static_cast<std::size_t>(parent[x])];
      x = static_cast<std::size_t>(parent[x]);
    }
    return x;
  };
  for (std::size_t k = 0; k + 1 < used.size(); k += 2) {
    const std::size_t lo = static_cast<std::size_t>(used[k]);
    const int ax = used[k + 1], b = (ax + 1) % 3, c = (ax + 2) % 3;
    const std::size_t sb = static_cast<std::size_t>(cstride[b]), sc = static_cast<std::size_t>(cstride[c]);
    const std::size_t r = find(lo);
    for (std::size_t v : {lo + sb, lo + sc, lo + sb + sc}) parent[find(v)] = static_cast<std::int32_t>(r);
  }
  const std::size_t root = find(static_cast<std::size_t>(used[0]));
  for (std::size_t k = 0; k + 1 < used.size(); k += 2)
    if (find(static_cast<std::size_t>(used[k])) != root) return false;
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
  if (mats.size() == 2) return interface_is_disk(B, label(mats[0]), label(mats[1]));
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
