#include "check/hausdorff.hpp"

#include "check/distance_engine.hpp"
#include "check/face_blocks.hpp"
#include "check/fidelity_reference.hpp"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <unordered_set>

#include "geometry/bvh.hpp"
#include "geometry/distance.hpp"
#include "geometry/predicates.hpp"

namespace hord::detail {


using namespace engine;

template <int D>
std::vector<MaterialFidelity> hausdorff_per_material(const HausdorffInput<D>& in) {
  const auto& faces = *in.faces;
  const auto& facets = *in.facets;
  std::map<std::int32_t, std::pair<std::vector<std::int32_t>, std::vector<std::int32_t>>> per;  // label -> (faces, facets)
  for (std::size_t i = 0; i < faces.size(); ++i)
    for (Label l : {faces[i].below, faces[i].above})
      if (l != in.background) per[l].first.push_back(static_cast<std::int32_t>(i));
  for (std::size_t i = 0; i < facets.size(); ++i)
    if (facets[i].inside != in.background) per[facets[i].inside].second.push_back(static_cast<std::int32_t>(i));

  // The materials in parallel (most are small: their builds alone would run
  // on one thread), each result in its label's slot.
  std::vector<std::pair<std::int32_t, const std::pair<std::vector<std::int32_t>, std::vector<std::int32_t>>*>> mats;
  for (const auto& [label, ids] : per) mats.emplace_back(label, &ids);
  std::vector<MaterialFidelity> out(mats.size());
  tbb::parallel_for(std::size_t(0), mats.size(), [&](std::size_t k) {
    const std::int32_t label = mats[k].first;
    const auto& ids = *mats[k].second;
    MaterialFidelity mf;
    mf.label = label;
    FaceTargets<D> image;
    image.build(faces, ids.first, in.grid->dims, in.scale, in.grid, static_cast<Label>(label), in.background);
    FacetTargets<D> mesh;
    mesh.build(facets, ids.second, *in.points, *in.ipoints, in.pair_slack);

    std::vector<SimplexPiece<D>> mesh_pieces(ids.second.size());
    for (std::size_t j = 0; j < ids.second.size(); ++j) mesh_pieces[j].c = mesh.tri[j];
    // The sources of h(I_L, M_L): L's faces, an aligned block of them as one
    // piece where the faces are lattice faces (fewer nearest searches: on aal
    // upsampled 2x every native face is a block of four; the branch and bound
    // splits a block into its faces where it needs to), else each face cut
    // into its lattice pieces.
    std::array<bool, D> blockable{};
    for (int a = 0; a < D; ++a) {
      blockable[static_cast<std::size_t>(a)] = true;
      for (int b = 0; b < D; ++b)
        if (b != a && in.scale[b] != 1.0) blockable[static_cast<std::size_t>(a)] = false;
    }
    std::vector<BoxPiece<D>> image_pieces;
    image_pieces.reserve(ids.first.size());
    for (const auto& blk : face_blocks<D>(faces, ids.first, image, blockable)) {
      const auto j = static_cast<std::size_t>(blk.faces[0]);
      if (blk.span == 2) {
        IVec<D> hi = image.cell_of(j);
        for (int b = 0; b < D; ++b)
          if (b != image.axis[j]) ++hi[b];
        image_pieces.push_back(BoxPiece<D>::from(image.rect(image.axis[j], image.cell_of(j), hi)));
        continue;
      }
      for_each_lattice_piece<D>(image.rect_of(j), [&](const geom::BoxFace<D>& r) { image_pieces.push_back(BoxPiece<D>::from(r)); });
    }

    mf.mesh_to_image = directed<D>(mesh_pieces, image, in.tolerance);
    mf.image_to_mesh = directed<D>(image_pieces, mesh, in.tolerance);
    out[k] = mf;
  });
  return out;
}

template std::vector<MaterialFidelity> hausdorff_per_material(const HausdorffInput<2>&);
template std::vector<MaterialFidelity> hausdorff_per_material(const HausdorffInput<3>&);

}  // namespace hord::detail
