// Invariants of the image as a union of closed voxel cubes (squares in 2D).
#include <algorithm>
#include <map>

#include "check/boundary_elements.hpp"
#include "check/complex_invariants.hpp"
#include "check/region_invariants.hpp"
#include "hord/topology.hpp"

namespace hord {

namespace {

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
  TopologyInvariants out;
  out.background = background;

  std::vector<Label> storage;
  const std::vector<Label>& lab = detail::grid_labels(g, storage);

  out.materials = region_invariants<D>(lab, dims, background);

  IVec<D> pdims{};
  for (int a = 0; a < D; ++a) pdims[a] = dims[a] + 1;
  std::int64_t npoints = 1;
  for (auto d : pdims) npoints *= d;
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
