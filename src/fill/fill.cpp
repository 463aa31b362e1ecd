#include "fill/fill.hpp"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "geometry/predicates.hpp"
#include "util/first_appearance.hpp"

namespace hord::fill {

namespace {
using Tet = LeafTet;
std::uint64_t pack(const octree::Lattice<3>& p) {
  return static_cast<std::uint64_t>(p[0]) | static_cast<std::uint64_t>(p[1]) << 21 | static_cast<std::uint64_t>(p[2]) << 42;
}
geom::I3 i3(const octree::Lattice<3>& p) { return {p[0], p[1], p[2]}; }
}  // namespace

bool plain_face(const surface::FaceFan& fan) {
  if (fan.ring.size() != 4) return false;
  for (auto ty : fan.sector)
    if (ty != fan.sector[0]) return false;
  return true;
}

Apex cone_apex(const std::vector<SideFace>& faces, bool one_material) {
  if (!one_material) return Apex::centre;
  // A corner apex sees the three sides through it flat: each must be one face
  // drawn plain (split by its diagonal through the apex, which every plain face
  // is, for its lowest and its highest corner). A quarter face on a far side
  // must be plain too: the corner's cone over a quarter's fan is too flat.
  auto allows = [&](bool high_apex) {
    for (const auto& f : faces) {
      if (f.high == high_apex && !(f.whole && f.plain)) return false;
      if (f.high != high_apex && !f.whole && !f.plain) return false;
    }
    return true;
  };
  if (allows(false)) return Apex::lowest_corner;
  if (allows(true)) return Apex::highest_corner;
  return Apex::centre;
}

void leaf_tets(const surface::LinearTree<3>& t, const surface::Analysis& an, std::size_t i, Label background, bool keep_background,
               double max_edge, std::vector<LeafTet>& out) {
  const auto& ls = an.leaf_labels[i];
  if (!keep_background && ls.n == 1 && ls.a == background) return;
  const auto a = t.anchor(i);
  const std::int32_t s = t.leaf_size(i);
  const std::int64_t first = an.leaf_face_offsets[i], last = an.leaf_face_offsets[i + 1];
  // A side is one minimal face or four (the neighbour across is smaller).
  const std::size_t n = static_cast<std::size_t>(last - first);
  std::array<surface::FaceFan, 24> fans;
  if (n > fans.size())  // a 2:1-balanced tree has at most four per side
    throw std::logic_error("fill: a leaf with more than 24 minimal faces (the tree is not 2:1 balanced)");
  std::vector<SideFace> sides(n);
  for (std::size_t j = 0; j < n; ++j) {
    const auto& f = an.faces[static_cast<std::size_t>(an.leaf_faces[static_cast<std::size_t>(first) + j])];
    fans[j] = surface::face_fan(f, an.face_info[static_cast<std::size_t>(an.leaf_faces[static_cast<std::size_t>(first) + j])]);
    // Under an edge bound a diagonal longer than it is not drawn.
    sides[j] = {f.anchor[static_cast<std::size_t>(f.axis)] != a[static_cast<std::size_t>(f.axis)], f.size == s,
                plain_face(fans[j]) && std::sqrt(2.0) * f.size <= max_edge};
  }
  const Apex apex = std::sqrt(3.0) * s <= max_edge ? cone_apex(sides, ls.n == 1) : Apex::centre;
  const octree::Lattice<3> P = apex == Apex::centre          ? octree::Lattice<3>{2 * a[0] + s, 2 * a[1] + s, 2 * a[2] + s}
                               : apex == Apex::lowest_corner ? octree::Lattice<3>{2 * a[0], 2 * a[1], 2 * a[2]}
                                                             : octree::Lattice<3>{2 * (a[0] + s), 2 * (a[1] + s), 2 * (a[2] + s)};
  for (std::size_t j = 0; j < n; ++j) {
    if (apex != Apex::centre && sides[j].high == (apex == Apex::highest_corner)) continue;  // a side through the apex
    const std::size_t fi = static_cast<std::size_t>(an.leaf_faces[static_cast<std::size_t>(first) + j]);
    const auto& fan = fans[j];
    const bool above = an.faces[fi].above == static_cast<std::int64_t>(i);  // the leaf is on the face's positive side
    auto mine = [&](surface::PairType ty) { return above ? surface::pair_above(ty) : surface::pair_below(ty); };
    if (sides[j].plain) {
      const Label l = mine(fan.sector[0]);
      if (!keep_background && l == background) continue;
      out.push_back({{P, fan.ring[0], fan.ring[1], fan.ring[2]}, l});
      out.push_back({{P, fan.ring[0], fan.ring[2], fan.ring[3]}, l});
      continue;
    }
    const std::size_t m = fan.ring.size();
    for (std::size_t k = 0; k < m; ++k) {
      const Label l = mine(fan.sector[k]);
      if (!keep_background && l == background) continue;
      out.push_back({{P, fan.centre, fan.ring[k], fan.ring[(k + 1) % m]}, l});
    }
  }
}

LatticeTets fill_octree(const surface::LinearTree<3>& t, const surface::Analysis& an, Label background,
                        bool keep_background, double max_edge) {
  // Leaves in parallel, a chunk at a time, each leaf writing its own block;
  // blocks appended in leaf order, so the result does not depend on the thread
  // count. Chunks bound the memory of the blocks (full coordinates per
  // tetrahedron, 3.5 times the final arrays) to a chunk's worth.
  constexpr std::size_t kChunk = 16384;
  LatticeTets out;
  util::FirstAppearance numbering;  // point ids by packed lattice key (21-bit fields: never all bits set)
  std::vector<const Tet*> tets;
  std::vector<std::size_t> fresh;
  std::vector<std::vector<Tet>> per_leaf(std::min(kChunk, t.size()));
  for (std::size_t first = 0; first < t.size(); first += kChunk) {
    const std::size_t last = std::min(t.size(), first + kChunk);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(first, last, 64), [&](const auto& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        auto& block = per_leaf[i - first];
        block.clear();
        leaf_tets(t, an, i, background, keep_background, max_edge, block);
        for (auto& tet : block)
          if (geom::orient3d(i3(tet.v[0]), i3(tet.v[1]), i3(tet.v[2]), i3(tet.v[3])) < 0) std::swap(tet.v[2], tet.v[3]);
      }
    });
    // The chunk's tetrahedra in leaf order, their points numbered by first
    // appearance (in parallel: the same numbers as one pass over them).
    tets.clear();
    for (std::size_t i = first; i < last; ++i)
      for (const auto& tet : per_leaf[i - first]) tets.push_back(&tet);
    const std::size_t base = out.tets.size();
    out.tets.resize(base + tets.size());
    out.labels.resize(base + tets.size());
    fresh.clear();
    numbering.number(
        4 * tets.size(), [&](std::size_t r) { return pack(tets[r / 4]->v[r % 4]); },
        [&](std::size_t r) -> std::int32_t& { return out.tets[base + r / 4][r % 4]; }, fresh);
    for (auto r : fresh) out.points.push_back(tets[r / 4]->v[r % 4]);
    tbb::parallel_for(std::size_t(0), tets.size(), [&](std::size_t k) { out.labels[base + k] = tets[k]->label; });
  }
  return out;
}

}  // namespace hord::fill
