#pragma once
#include "hord/check.hpp"

namespace hord::detail {

// Angles of every cell in world space: the 6 dihedral angles of a tetrahedron,
// the 3 angles of a triangle. Cells with a repeated vertex are skipped.
template <int D>
QualityReport mesh_quality(const Mesh<D>& mesh);

// The angles of one cell, degrees.
std::array<double, 6> dihedral_angles(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c, const Vec<3>& d);
std::array<double, 3> triangle_angles(const Vec<2>& a, const Vec<2>& b, const Vec<2>& c);

}  // namespace hord::detail
