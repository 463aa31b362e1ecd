// Invariants of the image as a union of closed voxel cubes (squares in 2D).
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <map>
#include <unordered_map>

#include "check/boundary_elements.hpp"
#include "complex_invariants.hpp"
#include "hord/topology.hpp"

namespace hord {

namespace {

template <int D>
IVec<D> unlinear(std::int64_t k, const IVec<D>& dims) {
  IVec<D> i{};
  for (int a = 0; a < D; ++a) i[a] = k % dims[a], k /= dims[a];
  return i;
}

template <int D>
std::int64_t linear(const IVec<D>& i, const IVec<D>& dims) {
  std::int64_t k = i[D - 1];
  for (int a = D - 2; a >= 0; --a) k = k * dims[a] + i[a];
  return k;
}

// Interfaces and material boundaries: voxel faces (pixel edges) between
// different labels; each face as a closed quad (segment) of lattice points,
// numbered in `pdims` with ids of type Id (32 bits when they fit: half the
// memory of the largest structure here).
template <int D, class Id>
void add_interfaces(TopologyInvariants& out, const std::vector<detail::ImageFace<D>>& voxel_faces, Label background,
                    const IVec<D>& pdims) {
  using detail::GroupedCell;
  constexpr int K = D == 3 ? 4 : 2;
  auto id_of = [&](const IVec<D>& c) { return static_cast<Id>(linear<D>(c, pdims)); };
  struct Face {
    Label lo, hi;
    std::array<Id, K> v;
  };
  std::vector<Face> faces;
  for (const auto& f : voxel_faces) {
    Face q{std::min(f.below, f.above), std::max(f.below, f.above), {}};
    IVec<D> c = f.p;
    if constexpr (D == 3) {
      const int b = (f.axis + 1) % 3, cc = (f.axis + 2) % 3;
      q.v[0] = id_of(c);
      c[b] += 1;
      q.v[1] = id_of(c);
      c[cc] += 1;
      q.v[2] = id_of(c);
      c[b] -= 1;
      q.v[3] = id_of(c);
    } else {
      q.v[0] = id_of(c);
      c[1 - f.axis] += 1;
      q.v[1] = id_of(c);
    }
    faces.push_back(q);
  }

  // Groups: one per label pair, one per material boundary.
  std::map<std::pair<Label, Label>, std::int32_t> pair_group;
  for (const auto& f : faces) pair_group.emplace(std::make_pair(f.lo, f.hi), 0);
  std::int32_t ng = 0;
  for (auto& [key, id] : pair_group) id = ng++;
  std::vector<std::int32_t> bnd_group(kMaxLabel + 1, -1);
  for (const auto& m : out.materials) bnd_group[static_cast<std::size_t>(m.label)] = ng++;
  std::vector<std::int64_t> group_facets(static_cast<std::size_t>(ng), 0);
  std::vector<GroupedCell<K, Id>> cells;
  cells.reserve(faces.size() * 3);
  std::pair<Label, Label> last_pair{1, 0};  // no face has lo > hi
  std::int32_t last_group = -1;
  for (const auto& f : faces) {
    if (last_pair != std::make_pair(f.lo, f.hi)) last_pair = {f.lo, f.hi}, last_group = pair_group[last_pair];
    const std::int32_t pg = last_group;
    cells.push_back({pg, f.v});
    for (Label l : {f.lo, f.hi})
      if (l != background) cells.push_back({bnd_group[l], f.v});
  }
  faces = {};
  for (const auto& c : cells) ++group_facets[static_cast<std::size_t>(c.group)];
  auto inv = detail::complex_invariants<K, Id>(std::move(cells), ng);
  out.interfaces = detail::interface_topologies(pair_group, group_facets, inv);
  for (auto& m : out.materials) m.boundary = inv[static_cast<std::size_t>(bnd_group[static_cast<std::size_t>(m.label)])];
}

}  // namespace

namespace detail {
template <int D>
TopologyInvariants image_topology(const IsoGrid<D>& g, Label background, const std::vector<ImageFace<D>>* faces) {
  const IVec<D> dims = g.dims;
  const std::int64_t n = g.size();
  TopologyInvariants out;
  out.background = background;

  std::vector<Label> storage;
  const std::vector<Label>& lab = detail::grid_labels(g, storage);

  // Region components: closed cubes touching anywhere are connected, so unite
  // with all 3^D - 1 neighbours (the forward half suffices).
  std::vector<IVec<D>> offsets;
  {
    IVec<D> o{};
    const int total = D == 3 ? 27 : 9;
    for (int c = 0; c < total; ++c) {
      int r = c;
      for (int a = 0; a < D; ++a) o[a] = r % 3 - 1, r /= 3;
      std::int64_t key = 0;
      for (int a = D - 1; a >= 0; --a) key = key * 3 + o[a];
      if (key > 0) offsets.push_back(o);
    }
  }
  // Union-find with the smallest index as every set's root, so the partition
  // fixes the roots. Built in slabs along the last axis in parallel (a slab's
  // unions stay inside its index range), then across the slab boundaries.
  detail::UnionFind uf(static_cast<std::size_t>(n));
  const std::int64_t layer = n / std::max<std::int64_t>(1, dims[D - 1]);  // voxels per last-axis layer
  const std::int64_t slabs = std::min<std::int64_t>(dims[D - 1], 32);
  auto slab_begin = [&](std::int64_t s) { return dims[D - 1] * s / slabs; };
  std::vector<std::int64_t> offset_index;  // linear index step of each offset
  for (const auto& o : offsets) {
    std::int64_t d = 0, stride = 1;
    for (int a = 0; a < D; ++a) d += o[a] * stride, stride *= dims[a];
    offset_index.push_back(d);
  }
  // Voxels k in [k0, k1) (whole last-axis layers), their coordinates carried
  // along (no division per voxel), uniting with neighbours below layer z_end.
  auto unite_range = [&](std::int64_t k0, std::int64_t k1, std::int64_t z_end) {
    IVec<D> i = unlinear<D>(k0, dims);
    for (std::int64_t k = k0; k < k1; ++k) {
      const Label l = lab[static_cast<std::size_t>(k)];
      if (l != background)
        for (std::size_t q = 0; q < offsets.size(); ++q) {
          const auto& o = offsets[q];
          bool in = true;
          for (int a = 0; a < D; ++a) {
            const std::int64_t j = i[a] + o[a];
            in &= j >= 0 && j < dims[a];
          }
          if (!in || i[D - 1] + o[D - 1] >= z_end) continue;
          const std::int64_t kj = k + offset_index[q];
          if (lab[static_cast<std::size_t>(kj)] == l) uf.unite(static_cast<std::int32_t>(k), static_cast<std::int32_t>(kj));
        }
      for (int a = 0; a < D; ++a) {  // the next voxel's coordinates
        if (++i[a] < dims[a]) break;
        i[a] = 0;
      }
    }
  };
  tbb::parallel_for(std::int64_t(0), slabs, [&](std::int64_t s) {
    const std::int64_t z0 = slab_begin(s), z1 = slab_begin(s + 1);
    unite_range(z0 * layer, z1 * layer, z1);
  });
  for (std::int64_t s = 1; s < slabs; ++s) {  // the last layer of each slab with the next slab's first
    const std::int64_t z = slab_begin(s) - 1;
    unite_range(z * layer, (z + 1) * layer, z + 2);
  }
  // Compact component ids in index order of their roots (= of first voxels).
  std::vector<std::int32_t> comp(static_cast<std::size_t>(n), -1);
  std::vector<Label> comp_label;
  // Roots numbered in index order: counted per chunk in parallel, then offset.
  constexpr std::int64_t kChunk = 1 << 16;
  const std::int64_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::int32_t> chunk_roots(static_cast<std::size_t>(chunks) + 1, 0);
  auto is_root = [&](std::int64_t k) { return lab[static_cast<std::size_t>(k)] != background && uf.parent[static_cast<std::size_t>(k)] == k; };
  tbb::parallel_for(std::int64_t(0), chunks, [&](std::int64_t c) {
    std::int32_t m = 0;
    for (std::int64_t k = c * kChunk; k < std::min(n, (c + 1) * kChunk); ++k) m += is_root(k);
    chunk_roots[static_cast<std::size_t>(c) + 1] = m;
  });
  for (std::int64_t c = 0; c < chunks; ++c) chunk_roots[static_cast<std::size_t>(c) + 1] += chunk_roots[static_cast<std::size_t>(c)];
  comp_label.resize(static_cast<std::size_t>(chunk_roots.back()));
  // A root's id goes in comp[root] first; the other voxels read it after.
  tbb::parallel_for(std::int64_t(0), chunks, [&](std::int64_t c) {
    std::int32_t id = chunk_roots[static_cast<std::size_t>(c)];
    for (std::int64_t k = c * kChunk; k < std::min(n, (c + 1) * kChunk); ++k)
      if (is_root(k)) comp[static_cast<std::size_t>(k)] = id, comp_label[static_cast<std::size_t>(id++)] = lab[static_cast<std::size_t>(k)];
  });
  tbb::combinable<std::vector<std::int64_t>> cells_local([] { return std::vector<std::int64_t>(kMaxLabel + 1, 0); });
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, n, 1 << 16), [&](const auto& r) {
    auto& cells = cells_local.local();
    for (std::int64_t k = r.begin(); k != r.end(); ++k) {
      const Label l = lab[static_cast<std::size_t>(k)];
      if (l == background) continue;
      ++cells[l];
      std::int32_t x = static_cast<std::int32_t>(k);  // read-only find: no compression races
      while (uf.parent[static_cast<std::size_t>(x)] != x) x = uf.parent[static_cast<std::size_t>(x)];
      if (x != k) comp[static_cast<std::size_t>(k)] = comp[static_cast<std::size_t>(x)];
    }
  });
  std::vector<std::int64_t> label_cells(kMaxLabel + 1, 0);
  cells_local.combine_each([&](const std::vector<std::int64_t>& c) {
    for (std::size_t l = 0; l < c.size(); ++l) label_cells[l] += c[l];
  });
  uf.parent = {};
  const std::size_t ncomp = comp_label.size();

  // Euler characteristic per component: every lattice cell of dimension k in
  // the closure of a component adds (-1)^k. A lattice cell is a point p and a
  // set S of axes it spans; its incident voxels vary in the axes not in S.
  IVec<D> pdims{};
  for (int a = 0; a < D; ++a) pdims[a] = dims[a] + 1;
  std::int64_t npoints = 1;
  for (auto d : pdims) npoints *= d;
  tbb::combinable<std::vector<std::int64_t>> chi_local([&] { return std::vector<std::int64_t>(ncomp, 0); });
  // By rows of lattice points along axis 0: a row touches the 2^(D-1) voxel
  // rows around it, and one whose voxel rows are all background (most of a
  // segmentation's box) is skipped whole.
  const std::int64_t voxel_rows = n / dims[0], point_rows = npoints / pdims[0];
  std::vector<char> row_labelled(static_cast<std::size_t>(voxel_rows), 0);
  tbb::parallel_for(std::int64_t(0), voxel_rows, [&](std::int64_t row) {
    const Label* l = lab.data() + row * dims[0];
    row_labelled[static_cast<std::size_t>(row)] = std::any_of(l, l + dims[0], [&](Label x) { return x != background; });
  });
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, point_rows, 64), [&](const auto& r) {
    auto& chi = chi_local.local();
    for (std::int64_t pr = r.begin(); pr != r.end(); ++pr) {
      IVec<D> p = unlinear<D>(pr * pdims[0], pdims);  // p[0] = 0
      // Voxel rows around the lattice row: bit a-1 of h picks p[a] - 1 or p[a].
      bool any_row = false;
      std::array<std::int64_t, (1 << (D - 1))> row_base{};  // linear index of voxel (0, row), or -1 outside
      for (int h = 0; h < (1 << (D - 1)); ++h) {
        std::int64_t row = 0, stride = 1;
        bool in = true;
        for (int a = 1; a < D; ++a) {
          const std::int64_t v = p[a] - 1 + ((h >> (a - 1)) & 1);
          in &= v >= 0 && v < dims[a];
          row += v * stride, stride *= dims[a];
        }
        row_base[static_cast<std::size_t>(h)] = in ? row * dims[0] : -1;
        any_row |= in && row_labelled[static_cast<std::size_t>(row)];
      }
      if (!any_row) continue;
      for (std::int64_t x = 0; x <= dims[0]; ++x) {
        p[0] = x;
        // Corner c: voxel x - 1 + (c & 1) of voxel row c >> 1.
        std::array<std::int32_t, (1 << D)> cc;
        bool any = false;
        for (int c = 0; c < (1 << D); ++c) {
          const std::int64_t vx = x - 1 + (c & 1), base = row_base[static_cast<std::size_t>(c >> 1)];
          const bool in = base >= 0 && vx >= 0 && vx < dims[0];
          const bool labelled = in && lab[static_cast<std::size_t>(base + vx)] != background;  // half the bytes of comp
          cc[static_cast<std::size_t>(c)] = labelled ? 0 : -1;
          any |= labelled;
        }
        if (!any) continue;
        for (int c = 0; c < (1 << D); ++c)
          if (cc[static_cast<std::size_t>(c)] == 0)
            cc[static_cast<std::size_t>(c)] = comp[static_cast<std::size_t>(row_base[static_cast<std::size_t>(c >> 1)] + x - 1 + (c & 1))];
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
          const std::int64_t sign = (__builtin_popcount(static_cast<unsigned>(S)) & 1) ? -1 : 1;
          for (int k = 0; k < nseen; ++k) chi[static_cast<std::size_t>(seen[k])] += sign;
        }
      }
    }
  });
  std::vector<std::int64_t> chi(ncomp, 0);
  chi_local.combine_each([&](const std::vector<std::int64_t>& c) {
    for (std::size_t i = 0; i < ncomp; ++i) chi[i] += c[i];
  });

  std::map<Label, std::size_t> mat_index;
  for (int l = 0; l <= kMaxLabel; ++l) {
    if (label_cells[l] == 0) continue;
    mat_index[static_cast<Label>(l)] = out.materials.size();
    MaterialTopology m;
    m.label = l;
    m.cells = label_cells[l];
    out.materials.push_back(m);
  }
  for (std::size_t c = 0; c < ncomp; ++c) out.materials[mat_index[comp_label[c]]].region.euler.push_back(chi[c]);
  for (auto& m : out.materials) std::sort(m.region.euler.begin(), m.region.euler.end());
  comp = {};

  std::vector<detail::ImageFace<D>> made;
  if (!faces) made = detail::image_faces(g, lab, background), faces = &made;
  if (npoints < (std::int64_t(1) << 31))
    add_interfaces<D, std::int32_t>(out, *faces, background, pdims);
  else
    add_interfaces<D, std::int64_t>(out, *faces, background, pdims);
  return out;
}

template TopologyInvariants image_topology(const IsoGrid<2>&, Label, const std::vector<ImageFace<2>>*);
template TopologyInvariants image_topology(const IsoGrid<3>&, Label, const std::vector<ImageFace<3>>*);
}  // namespace detail

template <int D>
TopologyInvariants image_topology(const IsoGrid<D>& g, Label background) {
  return detail::image_topology<D>(g, background, nullptr);
}

template TopologyInvariants image_topology(const IsoGrid<2>&, Label);
template TopologyInvariants image_topology(const IsoGrid<3>&, Label);

}  // namespace hord
