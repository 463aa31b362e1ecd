// Per-material two-sided fidelity of a lattice surface (triangles in 3D,
// segments in 2D) against the reference voxel faces (pixel edges; the native
// voxels, see fidelity_reference.hpp), certified by the engine of `hord
// check`; the leaves responsible for a violation are marked for splitting.
// Shared by the octree (3D) and quadtree (2D) loops.
#pragma once
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <cmath>
#include <algorithm>
#include <compare>
#include <limits>
#include <map>
#include <vector>

#include "check/boundary_elements.hpp"
#include "check/distance_engine.hpp"
#include "check/fidelity_reference.hpp"
#include "check/validity.hpp"
#include "geometry/bvh.hpp"
#include "octree/linear_tree.hpp"
#include "octree/rooted_grid.hpp"

namespace hord::surface {

// What one round's check proved, for the next round on a refined surface
// (the reference and the bounds do not change between rounds):
// - a facet of material L certified within h_mi of L's reference is certified
//   again wherever it reappears (the same triangle against the same faces);
// - a reference piece of L certified within h_im of L's surface stays so if
//   no facet of L removed since lies within h_im of it: the facets within
//   h_im of each of its points are all still there, so no distance grew.
// Everything else is checked again. The result is the full check's, except
// that a piece certified before is not re-certified by the (tolerance-limited)
// branch and bound on the new surface.
template <int D>
struct FidelityMemo {
  struct Key {  // L's facet: its sorted lattice vertices, packed
    std::array<std::uint64_t, D> v;
    auto operator<=>(const Key&) const = default;
  };
  struct Material {
    std::vector<Key> facets;       // sorted
    std::vector<char> facet_ok;    // per sorted facet: certified for h(M,I)
    std::vector<char> piece_ok;    // per reference piece (fixed order): certified for h(I,M)
    bool all_ok = false;
  };
  std::map<Label, Material> materials;
  // Work done in the last call, for the profile: facets and pieces checked.
  std::int64_t facets_checked = 0, pieces_checked = 0;
};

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
  FidelityMemo<D>* memo = nullptr;  // null: check everything
};

namespace detail_fidelity {
template <int D>
std::uint64_t pack_lattice(const octree::Lattice<D>& p) {
  std::uint64_t k = 0;
  for (int a = D - 1; a >= 0; --a) k = k << 21 | static_cast<std::uint64_t>(p[a]);
  return k;
}
template <int D>
octree::Lattice<D> unpack_lattice(std::uint64_t k) {
  octree::Lattice<D> p{};
  for (int a = 0; a < D; ++a) p[a] = static_cast<std::int32_t>(k & ((std::uint64_t(1) << 21) - 1)), k >>= 21;
  return p;
}

// Per piece: certified before (piece_ok) and farther than `reach` (box to box)
// from every removed facet's box, so still certified.
template <int D>
std::vector<char> far_from_removed(const std::vector<detail::engine::BoxPiece<D>>& pieces, const std::vector<char>& piece_ok,
                                   const std::vector<geom::P<D>>& gone_lo, const std::vector<geom::P<D>>& gone_hi, double reach) {
  constexpr std::size_t N = detail::engine::BoxPiece<D>::N;
  geom::Bvh<D> gone;
  gone.build(gone_lo, gone_hi);
  std::vector<char> known(pieces.size(), 0);
  tbb::parallel_for(std::size_t(0), pieces.size(), [&](std::size_t k) {
    if (!piece_ok[k]) return;
    const auto &plo = pieces[k].c[0], &phi = pieces[k].c[N - 1];
    geom::P<D> lo = plo, hi = phi;
    for (int a = 0; a < D; ++a) lo[a] -= reach, hi[a] += reach;
    bool near = false;
    gone.overlapping(lo, hi, [&](std::int32_t g) {
      double d2 = 0;  // box distance from the piece to the removed facet's box
      for (int a = 0; a < D; ++a) {
        const double gap = std::max({0.0, gone_lo[static_cast<std::size_t>(g)][a] - phi[a], plo[a] - gone_hi[static_cast<std::size_t>(g)][a]});
        d2 += gap * gap;
      }
      near = near || d2 <= reach * reach;
    });
    known[k] = !near;
  });
  return known;
}

// The facets `ids` whose box meets some piece's box grown by `reach`: the
// others are farther than the bound from every such piece, so they cannot
// certify it (dropping them only makes distances larger).
template <int D>
std::vector<std::int32_t> facets_near(const std::vector<detail::MeshFacet<D>>& facets, const std::vector<std::int32_t>& ids,
                                      const std::vector<Vec<D>>& u, const std::vector<detail::engine::BoxPiece<D>>& all,
                                      const std::vector<std::uint32_t>& pieces, double reach) {
  constexpr std::size_t N = detail::engine::BoxPiece<D>::N;
  std::vector<geom::P<D>> lo(pieces.size()), hi(pieces.size());
  for (std::size_t q = 0; q < pieces.size(); ++q) {
    const auto& piece = all[pieces[q]];
    lo[q] = piece.c[0], hi[q] = piece.c[N - 1];
    for (int a = 0; a < D; ++a) lo[q][a] -= reach, hi[q][a] += reach;
  }
  geom::Bvh<D> near;
  near.build(lo, hi);
  std::vector<char> keep(ids.size(), 0);
  tbb::parallel_for(std::size_t(0), ids.size(), [&](std::size_t k) {
    const auto& f = facets[static_cast<std::size_t>(ids[k])];
    geom::P<D> flo = u[static_cast<std::size_t>(f.v[0])], fhi = flo;
    for (int j = 1; j < D; ++j)
      for (int a = 0; a < D; ++a)
        flo[a] = std::min(flo[a], u[static_cast<std::size_t>(f.v[j])][a]), fhi[a] = std::max(fhi[a], u[static_cast<std::size_t>(f.v[j])][a]);
    bool any = false;
    near.overlapping(flo, fhi, [&](std::int32_t q) {
      bool hit = true;
      for (int a = 0; a < D; ++a) hit = hit && !(fhi[a] < lo[static_cast<std::size_t>(q)][a] || flo[a] > hi[static_cast<std::size_t>(q)][a]);
      any = any || hit;
    });
    keep[k] = any;
  });
  std::vector<std::int32_t> subset;
  for (std::size_t k = 0; k < ids.size(); ++k)
    if (keep[k]) subset.push_back(ids[k]);
  return subset;
}
}  // namespace detail_fidelity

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
  const double h_mi = detail::certify_limit(in.h_mi), h_im = detail::certify_limit(in.h_im);
  if (in.memo) in.memo->facets_checked = in.memo->pieces_checked = 0;
  // The small materials are checked in parallel (each one's check is also
  // parallel inside, but one small material at a time left a core idle). Each
  // gathers its own verdict and leaves to split; they are merged after,
  // in material order, so nothing depends on the scheduling.
  using Memo = FidelityMemo<D>;
  struct PerMaterial {
    Label label = 0;
    const std::pair<std::vector<std::int32_t>, std::vector<std::int32_t>>* ids = nullptr;
    typename Memo::Material* old = nullptr;  // what the last round proved, if anything
    typename Memo::Material* out = nullptr;  // this round's record
    FidelityVerdict verdict;
    std::vector<std::int64_t> marks;
    std::int64_t facets_checked = 0, pieces_checked = 0;
  };
  std::vector<PerMaterial> work;
  for (const auto& [label, ids] : per) {
    PerMaterial m;
    m.label = label, m.ids = &ids;
    if (in.memo) {
      auto it = in.memo->materials.find(label);
      if (it != in.memo->materials.end()) m.old = &it->second;
      m.out = &in.memo->materials[label];  // std::map: the nodes stay put
    }
    work.push_back(std::move(m));
  }
  auto check_material = [&](PerMaterial& pm) {
    const auto& ids = *pm.ids;
    FidelityVerdict& verdict = pm.verdict;
    bool marked = false;
    auto mark = [&](std::int64_t leaf) {
      if (leaf >= 0 && in.tree->levels[static_cast<std::size_t>(leaf)] > 0) pm.marks.push_back(leaf), marked = true;
    };
    const std::size_t nf = ids.second.size();
    // This round's facets of L by key, and what the last round proved of them.
    typename Memo::Material* old = pm.old;
    std::vector<typename Memo::Key> keys;
    std::vector<std::uint32_t> by_key;  // facet indices (into ids.second) in key order
    std::vector<char> facet_known(nf, 0);  // certified last round
    std::vector<P<D>> gone_lo, gone_hi;  // boxes of L's facets gone since
    if (in.memo) {
      keys.resize(nf);
      by_key.resize(nf);
      for (std::size_t k = 0; k < nf; ++k) {
        const auto& f = facets[static_cast<std::size_t>(ids.second[k])];
        for (int j = 0; j < D; ++j) keys[k].v[j] = detail_fidelity::pack_lattice<D>(pts[static_cast<std::size_t>(f.v[j])]);
        std::sort(keys[k].v.begin(), keys[k].v.end());
        by_key[k] = static_cast<std::uint32_t>(k);
      }
      // Keys are unique up to identical facets, whose order does not matter.
      tbb::parallel_sort(by_key.begin(), by_key.end(), [&](std::uint32_t x, std::uint32_t y) { return keys[x] < keys[y] || (keys[x] == keys[y] && x < y); });
      if (old) {
        std::size_t i = 0, j = 0;  // merge: current (by_key) against old (sorted)
        while (i < nf || j < old->facets.size()) {
          if (j == old->facets.size() || (i < nf && keys[by_key[i]] < old->facets[j])) {
            ++i;
          } else if (i == nf || old->facets[j] < keys[by_key[i]]) {
            P<D> lo, hi;
            for (int a = 0; a < D; ++a) lo[a] = std::numeric_limits<double>::infinity(), hi[a] = -lo[a];
            for (auto v : old->facets[j].v) {
              const Vec<D> q = in.rooted->to_u(detail_fidelity::unpack_lattice<D>(v));
              for (int a = 0; a < D; ++a) lo[a] = std::min(lo[a], q[a]), hi[a] = std::max(hi[a], q[a]);
            }
            gone_lo.push_back(lo), gone_hi.push_back(hi);
            ++j;
          } else {
            facet_known[by_key[i]] = old->facet_ok[j];
            ++i, ++j;
          }
        }
        // Unchanged surface, all certified last time: nothing to check.
        if (gone_lo.empty() && old->all_ok && old->facets.size() == nf) return;
      }
    }
    FaceTargets<D> image;
    image.build(faces, ids.first, in.ref->grid.dims, in.ref->scale, &in.ref->grid, pm.label, in.background);
    // h(M_L, I_L): every surface facet of L within h_mi of L's voxel faces.
    std::vector<SimplexPiece<D>> mp;
    std::vector<std::uint32_t> mp_facet;
    for (std::size_t k = 0; k < nf; ++k) {
      if (facet_known[k]) continue;
      SimplexPiece<D> sp;
      const auto& f = facets[static_cast<std::size_t>(ids.second[k])];
      for (int j = 0; j < D; ++j) sp.c[static_cast<std::size_t>(j)] = u[static_cast<std::size_t>(f.v[j])];
      mp.push_back(sp), mp_facet.push_back(static_cast<std::uint32_t>(k));
    }
    const auto bad_m = violations<D>(mp, image, h_mi, in.tolerance);
    std::vector<char> facet_bad(nf, 0);
    for (std::size_t q = 0; q < mp.size(); ++q) {
      if (!bad_m[q]) continue;
      const std::size_t k = mp_facet[q];
      facet_bad[k] = 1;
      ++verdict.violations;
      marked = false;
      for (auto leaf : (*in.owners)[static_cast<std::size_t>(facet_of[static_cast<std::size_t>(ids.second[k])])]) mark(leaf);
      verdict.splittable += marked;
    }
    // h(I_L, M_L): every voxel face of L within h_im of L's surface.
    std::vector<BoxPiece<D>> ip;
    std::vector<std::int32_t> piece_face;
    for (std::size_t k = 0; k < ids.first.size(); ++k)
      detail::for_each_lattice_piece<D>(image.rect_of(k), [&](const geom::BoxFace<D>& r) {
        ip.push_back(BoxPiece<D>::from(r));
        piece_face.push_back(static_cast<std::int32_t>(k));
      });
    // Pieces to check: all, or (with a memo) those not certified last time
    // and those within h_im of a removed facet.
    std::vector<char> piece_known(ip.size(), 0);
    if (old && old->piece_ok.size() == ip.size()) piece_known = detail_fidelity::far_from_removed<D>(ip, old->piece_ok, gone_lo, gone_hi, h_im + in.tolerance);
    // The pieces to check, by index into ip (a copy of them was the largest
    // transient of a round: liver, 104 B per piece); all of them when none is
    // known (the first round, or a surface changed everywhere).
    const bool check_all = std::find(piece_known.begin(), piece_known.end(), 1) == piece_known.end();
    std::vector<std::uint32_t> check_piece;
    if (!check_all)
      for (std::size_t k = 0; k < ip.size(); ++k)
        if (!piece_known[k]) check_piece.push_back(static_cast<std::uint32_t>(k));
    const std::size_t n_check = check_all ? ip.size() : check_piece.size();
    // The targets: L's facets, or when few pieces are left to check, only the
    // facets within reach of one (facets_near).
    FacetTargets<D> mesh;
    if (n_check) {
      if (n_check * 4 < ip.size())
        mesh.build(facets, detail_fidelity::facets_near<D>(facets, ids.second, u, ip, check_piece, h_im + in.tolerance), u, iu, 0.0);
      else
        mesh.build(facets, ids.second, u, iu, 0.0);
    }
    std::vector<char> bad_i = violations<D>(ip, mesh, h_im, in.tolerance, check_all ? nullptr : &check_piece);
    if (!check_all) {
      const std::vector<char> bad_c = std::move(bad_i);
      bad_i.assign(ip.size(), 0);
      for (std::size_t q = 0; q < check_piece.size(); ++q) bad_i[check_piece[q]] = bad_c[q];
    }
    std::int32_t last = -1;
    for (std::size_t k = 0; k < ip.size(); ++k) {
      if (!bad_i[k] || piece_face[k] == last) continue;
      last = piece_face[k];
      ++verdict.violations;
      marked = false;
      leaves_near_face<D>(*in.tree, *in.rooted, image.rect_of(static_cast<std::size_t>(last)), in.ref->offsets, mark);
      verdict.splittable += marked;
    }
    if (in.memo) {
      pm.facets_checked = static_cast<std::int64_t>(mp.size());
      pm.pieces_checked = static_cast<std::int64_t>(n_check);
      auto& m = *pm.out;
      m.facets.resize(nf);
      m.facet_ok.resize(nf);
      bool all = true;
      for (std::size_t i = 0; i < nf; ++i) {
        m.facets[i] = keys[by_key[i]];
        m.facet_ok[i] = !facet_bad[by_key[i]];
        all = all && m.facet_ok[i];
      }
      m.piece_ok.resize(ip.size());
      for (std::size_t k = 0; k < ip.size(); ++k) {
        m.piece_ok[k] = !bad_i[k];
        all = all && m.piece_ok[k];
      }
      m.all_ok = all;
    }
  };
  // A large material alone (its own check is parallel, and two large ones at
  // once would hold both one's targets: liver's peak grew by 48 MB), then the
  // small ones together.
  std::size_t total = 0;
  for (const auto& pm : work) total += pm.ids->first.size() + pm.ids->second.size();
  auto large = [&](const PerMaterial& pm) { return 8 * (pm.ids->first.size() + pm.ids->second.size()) > total; };
  std::vector<std::size_t> small;
  for (std::size_t k = 0; k < work.size(); ++k) {
    if (large(work[k])) check_material(work[k]);
    else small.push_back(k);
  }
  tbb::parallel_for(std::size_t(0), small.size(), std::size_t(1), [&](std::size_t k) { check_material(work[small[k]]); });
  FidelityVerdict verdict;
  for (const auto& pm : work) {
    verdict.violations += pm.verdict.violations;
    verdict.splittable += pm.verdict.splittable;
    for (auto leaf : pm.marks) split[static_cast<std::size_t>(leaf)] = 1;
    if (in.memo) in.memo->facets_checked += pm.facets_checked, in.memo->pieces_checked += pm.pieces_checked;
  }
  return verdict;
}

}  // namespace hord::surface
