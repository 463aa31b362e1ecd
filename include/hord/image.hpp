// Label images in 2D and 3D and their world frame.
//
// World coordinates follow ITK: voxel index i (continuous) maps to
//   world = origin + direction * (spacing ∘ i),
// so voxel i is the box i ± ½ in index space.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hord {

using Label = std::uint16_t;  // material labels 0..65535
inline constexpr int kMaxLabel = 65535;

template <int D>
using Vec = std::array<double, D>;
template <int D>
using IVec = std::array<std::int64_t, D>;

template <int D>
struct Frame {
  Vec<D> origin{};                    // world position of the centre of voxel 0
  Vec<D> spacing{};                   // voxel size along each index axis, > 0
  std::array<double, D * D> direction{};  // row-major; column a = world direction of index axis a

  static Frame identity();
  // Continuous index -> world.
  Vec<D> to_world(const Vec<D>& index) const;
  // World -> continuous index (direction is orthonormal up to rounding; the
  // inverse is computed, not assumed to be the transpose).
  Vec<D> to_index(const Vec<D>& world) const;
  bool direction_is_identity() const;
  double min_spacing() const;
  bool isotropic(double rel_tol = 1e-6) const;
};

template <int D>
struct LabelImage {
  static constexpr int dimension = D;
  IVec<D> dims{};  // voxels per axis; axis 0 varies fastest in `labels`
  Frame<D> frame = Frame<D>::identity();
  std::vector<Label> labels;

  std::int64_t size() const {
    std::int64_t n = 1;
    for (auto d : dims) n *= d;
    return n;
  }
  std::int64_t linear(const IVec<D>& i) const {
    std::int64_t k = i[D - 1];
    for (int a = D - 2; a >= 0; --a) k = k * dims[a] + i[a];
    return k;
  }
  bool inside(const IVec<D>& i) const {
    for (int a = 0; a < D; ++a)
      if (i[a] < 0 || i[a] >= dims[a]) return false;
    return true;
  }
  Label at(const IVec<D>& i) const { return labels[static_cast<std::size_t>(linear(i))]; }
  // Outside the image counts as `outside` (the background).
  Label at_or(const IVec<D>& i, Label outside) const { return inside(i) ? at(i) : outside; }
};

using Image2 = LabelImage<2>;
using Image3 = LabelImage<3>;

// Labels present and their voxel counts, sorted by label.
struct LabelCount {
  Label label;
  std::int64_t voxels;
};
template <int D>
std::vector<LabelCount> count_labels(const LabelImage<D>& image);

}  // namespace hord
