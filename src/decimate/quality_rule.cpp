#include "decimate/quality_rule.hpp"

#include <cmath>
#include <cstdlib>
#include <numbers>

#include "hord/error.hpp"

namespace hord::decimate {

QualityRule::QualityRule(double angle) {
  const double c = std::cos((angle + 1e-6) * std::numbers::pi / 180.0);
  cos2 = c * c;
}

std::int64_t orient64(const std::array<L3, 4>& p) {
  const std::int64_t ux = p[1][0] - p[0][0], uy = p[1][1] - p[0][1], uz = p[1][2] - p[0][2];
  const std::int64_t vx = p[2][0] - p[0][0], vy = p[2][1] - p[0][1], vz = p[2][2] - p[0][2];
  const std::int64_t wx = p[3][0] - p[0][0], wy = p[3][1] - p[0][1], wz = p[3][2] - p[0][2];
  return ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
}

bool QualityRule::small(const std::array<L3, 4>& t) {
  for (int k = 1; k < 4; ++k)
    for (int a = 0; a < 3; ++a)
      if (std::abs(t[static_cast<std::size_t>(k)][a] - t[0][a]) >= (1 << 13)) return false;
  return true;
}

bool QualityRule::dihedral_ok(const std::array<L3, 4>& t) const {
  // Outward-ish face normals (consistent orientation); the dihedral angle at
  // the edge shared by faces k and l is pi minus the angle between n_k and n_l.
  static const int F[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  std::array<std::array<std::int64_t, 3>, 4> n;
  std::array<std::int64_t, 4> nn;
  for (int k = 0; k < 4; ++k) {
    const auto& p0 = t[static_cast<std::size_t>(F[k][0])];
    const auto& p1 = t[static_cast<std::size_t>(F[k][1])];
    const auto& p2 = t[static_cast<std::size_t>(F[k][2])];
    const std::int64_t ux = p1[0] - p0[0], uy = p1[1] - p0[1], uz = p1[2] - p0[2];
    const std::int64_t vx = p2[0] - p0[0], vy = p2[1] - p0[1], vz = p2[2] - p0[2];
    auto& m = n[static_cast<std::size_t>(k)];
    m = {uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx};
    nn[static_cast<std::size_t>(k)] = m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
  }
  for (int k = 0; k < 4; ++k)
    for (int l = k + 1; l < 4; ++l) {
      const auto& x = n[static_cast<std::size_t>(k)];
      const auto& y = n[static_cast<std::size_t>(l)];
      const std::int64_t d = x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
      if (d >= 0) continue;  // dihedral angle >= 90°
      // Bad when d^2 > cos2 |n_k|^2 |n_l|^2. Filter in doubles (each factor
      // within 2^-53 of its integer), decide near the threshold in long double.
      const double dd = static_cast<double>(d), lhs = dd * dd;
      const double rhs = cos2 * static_cast<double>(nn[static_cast<std::size_t>(k)]) * static_cast<double>(nn[static_cast<std::size_t>(l)]);
      if (lhs > rhs * (1 + 1e-14)) return false;
      if (lhs < rhs * (1 - 1e-14)) continue;
      const long double ld = static_cast<long double>(d);
      const long double lr = static_cast<long double>(cos2) * static_cast<long double>(nn[static_cast<std::size_t>(k)]) *
                             static_cast<long double>(nn[static_cast<std::size_t>(l)]);
      if (ld * ld > lr) return false;
    }
  return true;
}

namespace {
// Tetrahedron t of a's star with a replaced by b: positive and good?
bool moved_ok(const State& s, std::int32_t t, std::int32_t a, std::int32_t b, const QualityRule& q) {
  const auto& c = s.tets[static_cast<std::size_t>(t)];
  std::array<L3, 4> p;
  for (int k = 0; k < 4; ++k) {
    const std::int32_t v = c[static_cast<std::size_t>(k)] == a ? b : c[static_cast<std::size_t>(k)];
    p[static_cast<std::size_t>(k)] = s.pts[static_cast<std::size_t>(v)];
  }
  if (!QualityRule::small(p)) throw Failure("decimation: leaf too large for 64-bit predicates");
  return orient64(p) > 0 && q.dihedral_ok(p);
}
}  // namespace

bool remembered_tet_refuses(const State& s, std::int32_t a, std::int32_t b, const QualityRule& q, std::int32_t hint) {
  return hint >= 0 && s.alive[static_cast<std::size_t>(hint)] && s.has(hint, a) && !s.has(hint, b) && !moved_ok(s, hint, a, b, q);
}

bool moved_tets_ok(const State& s, const Star& a, std::int32_t b, const QualityRule& q, std::int32_t& hint, bool hint_tested) {
  if (!hint_tested && remembered_tet_refuses(s, a.v, b, q, hint)) return false;
  for (auto t : a.tets) {
    if (t == hint || s.has(t, b)) continue;
    if (!moved_ok(s, t, a.v, b, q)) {
      hint = t;
      return false;
    }
  }
  return true;
}

}  // namespace hord::decimate
