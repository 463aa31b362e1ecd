// Element-size rule of a collapse a -> b (--max-edge): every edge the collapse
// creates, (b, y) for y a vertex of a's star, is at most the bound. Lattice
// lengths are compared squared in integers (half-voxel units), so the rule is
// exact; the octree's leaf bound (surface/size_splits.hpp) makes the fill
// satisfy it, and the rule keeps it through decimation.
#pragma once
#include <cstdint>
#include <limits>
#include <optional>

#include "decimate/mesh_state.hpp"

namespace hord::decimate {

struct EdgeLengthRule {
  // Largest allowed squared length in half-voxel lattice units; no bound when
  // it is the int64 maximum.
  std::int64_t max_len2 = std::numeric_limits<std::int64_t>::max();

  // The rule for edges of at most `voxels` (iso voxels); none when empty.
  static EdgeLengthRule at_most(std::optional<double> voxels);
  bool active() const { return max_len2 != std::numeric_limits<std::int64_t>::max(); }

  template <std::size_t D>
  bool ok(const std::array<std::int32_t, D>& p, const std::array<std::int32_t, D>& q) const {
    std::int64_t l2 = 0;
    for (std::size_t k = 0; k < D; ++k) {
      const std::int64_t d = std::int64_t(p[k]) - q[k];
      l2 += d * d;
    }
    return l2 <= max_len2;
  }
};

// The rule on a's star: every vertex y of a tetrahedron of a that does not
// hold b (the tetrahedra that move) is within the bound of b.
bool new_edges_ok(const State& s, const Star& a, std::int32_t b, const EdgeLengthRule& r);

}  // namespace hord::decimate
