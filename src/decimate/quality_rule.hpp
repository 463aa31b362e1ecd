// Quality rule of a collapse a -> b (HORD §3.3, rule 1): every tetrahedron
// that moves (a's, without b) stays positively oriented and keeps every
// dihedral angle at least the bound. Exact integer normals on the lattice; a
// floating-point filter decides all but the cases within 1e-14 (relative) of
// the threshold, which the 64-bit-mantissa comparison decides. The threshold
// is taken a hair (1e-6°) above the bound so that a later floating-point
// measurement of an accepted angle still reads >= the bound.
#pragma once
#include <array>
#include <cstdint>

#include "decimate/mesh_state.hpp"

namespace hord::decimate {

struct QualityRule {
  double cos2 = 0;  // cos^2 of the angle threshold
  explicit QualityRule(double angle_degrees = 15.0);
  // Every dihedral angle of tetrahedron t (positively oriented) >= the threshold.
  bool dihedral_ok(const std::array<L3, 4>& t) const;
  // Lattice differences below 2^13: the 64-bit predicates are exact.
  static bool small(const std::array<L3, 4>& t);
};

// Orientation (six times the signed volume) of small lattice tetrahedra, exact in int64.
std::int64_t orient64(const std::array<L3, 4>& p);

// The rule: every tetrahedron of a (a's star, without those holding b) with a
// replaced by b is positive and good. `hint` (a tetrahedron id, or -1) is
// tried first and is set to the one that failed: a vertex that failed once
// usually fails on the same tetrahedron again. Throws Failure when a leaf is
// too large for the 64-bit predicates.
// `hint_tested`: remembered_tet_refuses(s, a.v, b, q, hint) was asked and
// said no, so the hint is not tried again.
bool moved_tets_ok(const State& s, const Star& a, std::int32_t b, const QualityRule& q, std::int32_t& hint,
                   bool hint_tested = false);

// moved_tets_ok's first test, without a's star: true when `hint` is one of
// a's tetrahedra that moves (alive, holding a, not b) and fails with a
// replaced by b; moved_tets_ok then refuses too. The driver asks it before
// building a's star: most attempts end here (aal: 6.6 M of 7.6 M are
// refused by the quality rule, nearly all on the remembered tetrahedron).
bool remembered_tet_refuses(const State& s, std::int32_t a, std::int32_t b, const QualityRule& q, std::int32_t hint);

}  // namespace hord::decimate
