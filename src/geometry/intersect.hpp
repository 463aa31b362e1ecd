// Exact intersection tests between closed segments and triangles on integer
// coordinates (built on the orientation predicates).
#pragma once
#include <algorithm>
#include <array>

#include "geometry/predicates.hpp"

namespace hord::geom {


inline int dominant_axis(const I3& a, const I3& b, const I3& c) {
  const i128 ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const i128 vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  i128 n[3] = {uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx};
  for (auto& x : n) x = x < 0 ? -x : x;
  return (n[0] >= n[1] && n[0] >= n[2]) ? 0 : (n[1] >= n[2] ? 1 : 2);
}

inline I2 drop(const I3& p, int axis) { return {p[(axis + 1) % 3], p[(axis + 2) % 3]}; }

inline bool segments_2d(const I2& p, const I2& q, const I2& a, const I2& b) {
  const int d1 = orient2d(p, q, a), d2 = orient2d(p, q, b);
  const int d3 = orient2d(a, b, p), d4 = orient2d(a, b, q);
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  auto on = [](const I2& x, const I2& y, const I2& z) {  // z on closed segment xy, given collinear
    return std::min(x[0], y[0]) <= z[0] && z[0] <= std::max(x[0], y[0]) && std::min(x[1], y[1]) <= z[1] &&
           z[1] <= std::max(x[1], y[1]);
  };
  if (d1 == 0 && on(p, q, a)) return true;
  if (d2 == 0 && on(p, q, b)) return true;
  if (d3 == 0 && on(a, b, p)) return true;
  if (d4 == 0 && on(a, b, q)) return true;
  return false;
}

inline bool point_in_triangle_2d(const I2& p, const I2& a, const I2& b, const I2& c) {
  const int s1 = orient2d(a, b, p), s2 = orient2d(b, c, p), s3 = orient2d(c, a, p);
  const bool neg = s1 < 0 || s2 < 0 || s3 < 0, pos = s1 > 0 || s2 > 0 || s3 > 0;
  return !(neg && pos);
}

inline bool segment_triangle(const I3& p, const I3& q, const I3& a, const I3& b, const I3& c) {
  const int sp = orient3d(a, b, c, p), sq = orient3d(a, b, c, q);
  if (sp * sq > 0) return false;
  if (sp == 0 && sq == 0) {
    const int ax = dominant_axis(a, b, c);
    const auto A = drop(a, ax), B = drop(b, ax), C = drop(c, ax), Pp = drop(p, ax), Q = drop(q, ax);
    return point_in_triangle_2d(Pp, A, B, C) || segments_2d(Pp, Q, A, B) || segments_2d(Pp, Q, B, C) ||
           segments_2d(Pp, Q, C, A);
  }
  const int s1 = orient3d(p, q, a, b), s2 = orient3d(p, q, b, c), s3 = orient3d(p, q, c, a);
  const bool neg = s1 < 0 || s2 < 0 || s3 < 0, pos = s1 > 0 || s2 > 0 || s3 > 0;
  return !(neg && pos);
}

inline bool triangles_intersect(const std::array<I3, 3>& t, const std::array<I3, 3>& s) {
  for (int i = 0; i < 3; ++i) {
    if (segment_triangle(t[i], t[(i + 1) % 3], s[0], s[1], s[2])) return true;
    if (segment_triangle(s[i], s[(i + 1) % 3], t[0], t[1], t[2])) return true;
  }
  return false;
}

inline bool segments_intersect(const std::array<I2, 2>& t, const std::array<I2, 2>& s) {
  return segments_2d(t[0], t[1], s[0], s[1]);
}


// Two triangles sharing exactly the vertex t[0] == s[0]: do they meet anywhere
// else? (Their intersection is convex, so it suffices to test the opposite
// edges against the other triangle and, when coplanar, the edges from v.)
inline bool triangles_meet_beyond_vertex(const std::array<I3, 3>& t, const std::array<I3, 3>& s) {
  if (segment_triangle(t[1], t[2], s[0], s[1], s[2]) || segment_triangle(s[1], s[2], t[0], t[1], t[2])) return true;
  if (orient3d(t[0], t[1], t[2], s[1]) == 0 && orient3d(t[0], t[1], t[2], s[2]) == 0) {
    // Coplanar: they overlap iff an edge from v of one enters the other beyond v.
    const int ax = dominant_axis(t[0], t[1], t[2]);
    const I2 v = drop(t[0], ax), a = drop(t[1], ax), b = drop(t[2], ax), c = drop(s[1], ax), d = drop(s[2], ax);
    auto inside_cone = [](const I2& o, const I2& x, const I2& y, const I2& p) {  // p strictly inside the angle x-o-y
      const int s1 = orient2d(o, x, p), s2 = orient2d(o, p, y), s0 = orient2d(o, x, y);
      return s0 != 0 && s1 == s0 && s2 == s0;
    };
    if (inside_cone(v, a, b, c) || inside_cone(v, a, b, d) || inside_cone(v, c, d, a) || inside_cone(v, c, d, b)) return true;
  }
  return false;
}

}  // namespace hord::geom
