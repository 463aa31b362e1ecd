// Components and Euler characteristics of unions of closed pixels, per group.
//
// The refinement's face analysis compares, on every minimal face of every
// active leaf and every round, the pixels of each material that continues
// through the face with the coarse face's sectors. complex_invariants<4> on
// those pixels as quads sorts every vertex and edge; this walks the grid once.
//
// Input: an nu × nv grid, group[u + nu * v] in [0, num_groups) or -1 (no
// pixel). Pixels of one group that share an edge or only a corner are
// connected (closed squares). Output: per group, the χ = V − E + F of each
// component, ascending; the same as complex_invariants<4> of the pixels as
// quads (u, v), (u+1, v), (u+1, v+1), (u, v+1) (tests/test_pixel_invariants).
#pragma once
#include <cstdint>
#include <vector>

#include "hord/topology.hpp"

namespace hord::detail {

std::vector<ComplexInvariants> pixel_invariants(const std::vector<std::int32_t>& group, std::int32_t nu, std::int32_t nv,
                                                std::int32_t num_groups);

}  // namespace hord::detail
