// Small mesh surgery for seeding defects in tests.
#pragma once
#include <cstdint>

#include "hord/image.hpp"
#include "hord/mesh.hpp"

namespace hord::test {

// Index of a cell whose centroid is nearest to the world point p, optionally
// restricted to cells with the given label.
template <int D>
std::size_t cell_near(const Mesh<D>& m, const Vec<D>& p, std::int32_t label = -1);

// Copy of `image` with every voxel whose index satisfies pred set to `label`.
template <int D, class Pred>
LabelImage<D> painted(LabelImage<D> image, Label label, Pred pred) {
  for (std::int64_t k = 0; k < image.size(); ++k) {
    IVec<D> i{};
    std::int64_t r = k;
    for (int a = 0; a < D; ++a) i[a] = r % image.dims[a], r /= image.dims[a];
    if (pred(i)) image.labels[static_cast<std::size_t>(k)] = label;
  }
  return image;
}

}  // namespace hord::test
