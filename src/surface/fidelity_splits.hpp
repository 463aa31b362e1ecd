// Per-material two-sided fidelity of a lattice surface (triangles in 3D,
// segments in 2D) against the image's voxel faces (pixel edges), certified by
// the engine of `hord check`; the leaves responsible for a violation are
// marked for splitting. Shared by the octree (3D) and quadtree (2D) loops.
#pragma once
#include <cmath>
#include <map>
#include <vector>

#include "check/boundary_elements.hpp"
#include "check/distance_engine.hpp"
#include "check/validity.hpp"
#include "octree/linear_tree.hpp"
#include "octree/rooted_grid.hpp"

namespace hord::surface {

template <int D>
struct FidelityInput {
  const IsoGrid<D>* grid = nullptr;
  const octree::RootedGrid<D>* rooted = nullptr;
  const octree::LinearTree<D>* tree = nullptr;
  const std::vector<octree::Lattice<D>>* points = nullptr;         // half-voxel lattice, root-local
  const std::vector<std::array<std::int32_t, D>>* facets = nullptr;
  const std::vector<std::array<Label, 2>>* sides = nullptr;
  const std::vector<std::array<std::int64_t, 2>>* owners = nullptr;  // leaves to split per facet, -1 none
  double h_im = 1, h_mi = 1, tolerance = 1e-3;
  Label background = 0;
};

// Marks in `split` the leaves (of level > 0) owning a facet of material L
// farther than h_mi from L's image boundary, and those holding an image face
// of L farther than h_im from L's surface. Returns the number of violations.
template <int D>
std::int64_t fidelity_splits(const FidelityInput<D>& in, const std::vector<detail::ImageFace<D>>& faces,
                             std::vector<char>& split) {
  using namespace detail::engine;
  const auto& pts = *in.points;
  std::vector<Vec<D>> u(pts.size());
  std::vector<std::array<std::int64_t, D>> iu(pts.size());
  for (std::size_t i = 0; i < u.size(); ++i) {
    u[i] = in.rooted->to_u(pts[i]);
    for (int a = 0; a < D; ++a) iu[i][a] = std::llround(u[i][a] * detail::kPredicateScale);
  }
  std::map<Label, std::pair<std::vector<std::int32_t>, std::vector<std::int32_t>>> per;
  for (std::size_t i = 0; i < faces.size(); ++i)
    for (Label l : {faces[i].below, faces[i].above})
      if (l != in.background) per[l].first.push_back(static_cast<std::int32_t>(i));
  // One facet per (surface facet, non-background side), remembering its facet.
  std::vector<detail::MeshFacet<D>> facets;
  std::vector<std::int32_t> facet_of;
  for (std::size_t t = 0; t < in.facets->size(); ++t)
    for (int s = 0; s < 2; ++s) {
      const Label l = (*in.sides)[t][static_cast<std::size_t>(s)];
      if (l == in.background) continue;
      per[l].second.push_back(static_cast<std::int32_t>(facets.size()));
      facets.push_back({l, (*in.sides)[t][static_cast<std::size_t>(1 - s)], (*in.facets)[t]});
      facet_of.push_back(static_cast<std::int32_t>(t));
    }
  std::int64_t bad = 0;
  auto mark = [&](std::int64_t leaf) {
    if (leaf >= 0 && in.tree->levels[static_cast<std::size_t>(leaf)] > 0) split[static_cast<std::size_t>(leaf)] = 1;
  };
  Vec<D> one{};
  one.fill(1.0);
  for (const auto& [label, ids] : per) {
    FaceTargets<D> image;
    image.build(faces, ids.first, in.grid->dims, one);
    FacetTargets<D> mesh;
    mesh.build(facets, ids.second, u, iu, 0.0);
    // h(M_L, I_L): every surface facet of L within h_mi of L's voxel faces.
    std::vector<SimplexPiece<D>> mp(ids.second.size());
    for (std::size_t k = 0; k < mp.size(); ++k) mp[k].c = mesh.tri[k];
    const auto bad_m = violations<D>(mp, image, in.h_mi, in.tolerance);
    for (std::size_t k = 0; k < mp.size(); ++k) {
      if (!bad_m[k]) continue;
      ++bad;
      for (auto leaf : (*in.owners)[static_cast<std::size_t>(facet_of[static_cast<std::size_t>(ids.second[k])])]) mark(leaf);
    }
    // h(I_L, M_L): every voxel face of L within h_im of L's surface.
    std::vector<BoxPiece<D>> ip(ids.first.size());
    for (std::size_t k = 0; k < ip.size(); ++k) ip[k] = BoxPiece<D>::from(image.rects[k]);
    const auto bad_i = violations<D>(ip, mesh, in.h_im, in.tolerance);
    for (std::size_t k = 0; k < ip.size(); ++k) {
      if (!bad_i[k]) continue;
      ++bad;
      const auto& f = faces[static_cast<std::size_t>(ids.first[k])];
      for (int side = 0; side < 2; ++side) {
        octree::Point<D> p{};
        for (int a = 0; a < D; ++a) p[a] = static_cast<std::int32_t>(f.p[a] - in.rooted->origin[a]);
        if (side == 0) p[static_cast<std::size_t>(f.axis)] -= 1;
        mark(in.tree->find_or_none(p));
      }
    }
  }
  return bad;
}

}  // namespace hord::surface
