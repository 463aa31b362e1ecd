// Per-material two-sided fidelity of a lattice surface (triangles in 3D,
// segments in 2D) against the reference voxel faces (pixel edges; the native
// voxels, see fidelity_reference.hpp), certified by the engine of `hord
// check`; the leaves responsible for a violation are marked for splitting.
// Shared by the octree (3D) and quadtree (2D) loops.
#pragma once
#include <cmath>
#include <map>
#include <vector>

#include "check/boundary_elements.hpp"
#include "check/distance_engine.hpp"
#include "check/fidelity_reference.hpp"
#include "check/validity.hpp"
#include "octree/linear_tree.hpp"
#include "octree/rooted_grid.hpp"

namespace hord::surface {

template <int D>
struct FidelityInput {
  const detail::FidelityReference<D>* ref = nullptr;
  const octree::RootedGrid<D>* rooted = nullptr;
  const octree::LinearTree<D>* tree = nullptr;
  const std::vector<octree::Lattice<D>>* points = nullptr;         // half-voxel lattice, root-local
  const std::vector<std::array<std::int32_t, D>>* facets = nullptr;
  const std::vector<std::array<Label, 2>>* sides = nullptr;
  const std::vector<std::array<std::int64_t, 2>>* owners = nullptr;  // leaves to split per facet, -1 none
  double h_im = 1, h_mi = 1, tolerance = 1e-3;
  Label background = 0;
};

// The number of violations found, and how many of them could mark a leaf to
// split (a violation whose leaves are all one voxel cannot be refined away).
struct FidelityVerdict {
  std::int64_t violations = 0, splittable = 0;
};

// Calls f(leaf) for every leaf holding an isotropic cell next to where the
// resampling can put reference face `r` (u-space): the face moved by at most
// `offsets` per axis (lattice_offsets), and the cells on both sides of it.
// Once those leaves are single voxels the surface there is the isotropic voxel
// boundary, which holds the resampled image of every point of r, so a bound
// >= lattice_offset_bound can always be met by refining.
template <int D, class F>
void leaves_near_face(const octree::LinearTree<D>& tree, const octree::RootedGrid<D>& rooted, const geom::BoxFace<D>& r,
                      const Vec<D>& offsets, F&& f) {
  IVec<D> lo{}, hi{};  // inclusive cell ranges
  for (int a = 0; a < D; ++a) {
    if (a == r.axis) {
      lo[a] = static_cast<std::int64_t>(std::floor(r.c - offsets[a])) - 1;
      hi[a] = static_cast<std::int64_t>(std::ceil(r.c + offsets[a]));
    } else {
      lo[a] = static_cast<std::int64_t>(std::floor(r.lo[a] - offsets[a]));
      hi[a] = static_cast<std::int64_t>(std::ceil(r.hi[a] + offsets[a])) - 1;
    }
  }
  IVec<D> j = lo;
  while (true) {
    octree::Point<D> p{};
    for (int a = 0; a < D; ++a) p[a] = static_cast<std::int32_t>(j[a] - rooted.origin[a]);
    f(tree.find_or_none(p));
    int a = 0;
    for (; a < D; ++a) {
      if (++j[a] <= hi[a]) break;
      j[a] = lo[a];
    }
    if (a == D) break;
  }
}

// Marks in `split` the leaves (of level > 0) owning a facet of material L
// farther than h_mi from L's reference boundary, and those near a reference
// face of L farther than h_im from L's surface.
template <int D>
FidelityVerdict fidelity_splits(const FidelityInput<D>& in, std::vector<char>& split) {
  const auto& faces = in.ref->faces;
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
  FidelityVerdict verdict;
  bool marked = false;
  auto mark = [&](std::int64_t leaf) {
    if (leaf >= 0 && in.tree->levels[static_cast<std::size_t>(leaf)] > 0) split[static_cast<std::size_t>(leaf)] = 1, marked = true;
  };
  const double h_mi = detail::certify_limit(in.h_mi), h_im = detail::certify_limit(in.h_im);
  for (const auto& [label, ids] : per) {
    FaceTargets<D> image;
    image.build(faces, ids.first, in.ref->grid.dims, in.ref->scale, &in.ref->grid, label, in.background);
    FacetTargets<D> mesh;
    mesh.build(facets, ids.second, u, iu, 0.0);
    // h(M_L, I_L): every surface facet of L within h_mi of L's voxel faces.
    std::vector<SimplexPiece<D>> mp(ids.second.size());
    for (std::size_t k = 0; k < mp.size(); ++k) mp[k].c = mesh.tri[k];
    const auto bad_m = violations<D>(mp, image, h_mi, in.tolerance);
    for (std::size_t k = 0; k < mp.size(); ++k) {
      if (!bad_m[k]) continue;
      ++verdict.violations;
      marked = false;
      for (auto leaf : (*in.owners)[static_cast<std::size_t>(facet_of[static_cast<std::size_t>(ids.second[k])])]) mark(leaf);
      verdict.splittable += marked;
    }
    // h(I_L, M_L): every voxel face of L within h_im of L's surface.
    std::vector<BoxPiece<D>> ip;
    std::vector<std::int32_t> piece_face;
    for (std::size_t k = 0; k < ids.first.size(); ++k)
      detail::for_each_lattice_piece<D>(image.rects[k], [&](const geom::BoxFace<D>& r) {
        ip.push_back(BoxPiece<D>::from(r));
        piece_face.push_back(static_cast<std::int32_t>(k));
      });
    const auto bad_i = violations<D>(ip, mesh, h_im, in.tolerance);
    std::int32_t last = -1;
    for (std::size_t k = 0; k < ip.size(); ++k) {
      if (!bad_i[k] || piece_face[k] == last) continue;
      last = piece_face[k];
      ++verdict.violations;
      marked = false;
      leaves_near_face<D>(*in.tree, *in.rooted, image.rects[static_cast<std::size_t>(last)], in.ref->offsets, mark);
      verdict.splittable += marked;
    }
  }
  return verdict;
}

}  // namespace hord::surface
