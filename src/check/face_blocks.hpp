// Aligned blocks of one material's voxel faces: the 2 x 2 faces (2 in 2D) of
// one plane whose lower corner has even coordinates along the plane's axes,
// when every one of them is a face of the material. One block is one convex
// piece (a rectangle), so distances certified or measured over it are the
// same point set as over its faces, with one query instead of four. Used by
// the decimation's h(I,M) witnesses and by `hord check`'s h(I,M) sources.
#pragma once
#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "check/boundary_elements.hpp"
#include "check/distance_engine.hpp"

namespace hord::detail {

template <int D>
struct FaceBlock {
  static constexpr int kFaces = 1 << (D - 1);
  // Positions in `ids` (see face_blocks): span 2, all kFaces, in the order of
  // their offsets along the plane's axes a + 1, a + 2 (the first fastest);
  // span 1, one face in faces[0] and -1 elsewhere.
  std::array<std::int32_t, kFaces> faces = [] {
    std::array<std::int32_t, kFaces> none{};
    none.fill(-1);
    return none;
  }();
  int span = 1;
};

// The blocks of the faces `ids` (indices into `faces`) of the material of `T`
// (T built from those ids), ordered by their first face in `ids`: every face
// is in exactly one. A face normal to axis a is in a block of span 2 when
// `blockable[a]` and its aligned block is all the material's faces
// (T.member); any other face is a block of its own.
template <int D>
std::vector<FaceBlock<D>> face_blocks(const std::vector<ImageFace<D>>& faces, const std::vector<std::int32_t>& ids,
                                      const engine::FaceTargets<D>& T, const std::array<bool, D>& blockable) {
  constexpr int kFaces = FaceBlock<D>::kFaces;
  std::vector<FaceBlock<D>> blocks;
  std::unordered_map<std::uint64_t, std::size_t> block_of;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const auto& f = faces[static_cast<std::size_t>(ids[k])];
    const int a = f.axis;
    IVec<D> q = f.p;
    for (int t = 1; t < D; ++t) q[(a + t) % D] -= q[(a + t) % D] & 1;
    bool whole = blockable[static_cast<std::size_t>(a)];
    for (int m = 0; m < kFaces && whole; ++m) {
      IVec<D> r = q;
      for (int t = 1; t < D; ++t) r[(a + t) % D] += (m >> (t - 1)) & 1;
      whole = T.member(a, r);
    }
    FaceBlock<D> single;
    if (!whole) {
      single.faces[0] = static_cast<std::int32_t>(k);
      blocks.push_back(single);
      continue;
    }
    const auto [it, fresh] = block_of.try_emplace(T.key(a, q), blocks.size());
    if (fresh) {
      single.span = 2;
      blocks.push_back(single);
    }
    int slot = 0;
    for (int t = 1; t < D; ++t) slot |= static_cast<int>(f.p[(a + t) % D] - q[(a + t) % D]) << (t - 1);
    blocks[it->second].faces[static_cast<std::size_t>(slot)] = static_cast<std::int32_t>(k);
  }
  return blocks;
}

}  // namespace hord::detail
