// Point-to-primitive distances in 2D and 3D (double precision). The squared
// distances are what the Hausdorff bounds are built from.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>

namespace hord::geom {

template <int D>
using P = std::array<double, D>;

template <int D>
inline double dot(const P<D>& a, const P<D>& b) {
  double s = 0;
  for (int i = 0; i < D; ++i) s += a[i] * b[i];
  return s;
}
template <int D>
inline P<D> sub(const P<D>& a, const P<D>& b) {
  P<D> r{};
  for (int i = 0; i < D; ++i) r[i] = a[i] - b[i];
  return r;
}
template <int D>
inline double dist2(const P<D>& a, const P<D>& b) {
  const auto d = sub<D>(a, b);
  return dot<D>(d, d);
}
inline P<3> cross(const P<3>& a, const P<3>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

template <int D>
inline double point_segment_dist2(const P<D>& p, const P<D>& a, const P<D>& b) {
  const auto ab = sub<D>(b, a), ap = sub<D>(p, a);
  const double L = dot<D>(ab, ab);
  double t = L > 0 ? dot<D>(ap, ab) / L : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  P<D> q{};
  for (int i = 0; i < D; ++i) q[i] = a[i] + t * ab[i];
  return dist2<D>(p, q);
}

// Ericson, Real-Time Collision Detection §5.1.5, with a fallback to the edges
// for degenerate (zero-area) triangles.
inline double point_triangle_dist2(const P<3>& p, const P<3>& a, const P<3>& b, const P<3>& c) {
  const auto ab = sub<3>(b, a), ac = sub<3>(c, a), ap = sub<3>(p, a);
  const auto n = cross(ab, ac);
  if (dot<3>(n, n) <= 1e-300)
    return std::min({point_segment_dist2<3>(p, a, b), point_segment_dist2<3>(p, b, c), point_segment_dist2<3>(p, a, c)});
  const double d1 = dot<3>(ab, ap), d2 = dot<3>(ac, ap);
  if (d1 <= 0 && d2 <= 0) return dist2<3>(p, a);
  const auto bp = sub<3>(p, b);
  const double d3 = dot<3>(ab, bp), d4 = dot<3>(ac, bp);
  if (d3 >= 0 && d4 <= d3) return dist2<3>(p, b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return point_segment_dist2<3>(p, a, b);
  const auto cp = sub<3>(p, c);
  const double d5 = dot<3>(ab, cp), d6 = dot<3>(ac, cp);
  if (d6 >= 0 && d5 <= d6) return dist2<3>(p, c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return point_segment_dist2<3>(p, a, c);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return point_segment_dist2<3>(p, b, c);
  // Inside the face region: distance to the plane.
  const double dn = dot<3>(ap, n);
  return dn * dn / dot<3>(n, n);
}

// Axis-aligned box face: all points with x[axis] = c and lo[b] <= x[b] <= hi[b]
// for the other axes b (a rectangle in 3D, a segment in 2D).
template <int D>
struct BoxFace {
  int axis = 0;
  double c = 0;
  P<D> lo{}, hi{};  // lo[axis] = hi[axis] = c
};

template <int D>
inline double point_boxface_dist2(const P<D>& p, const BoxFace<D>& f) {
  double s = 0;
  for (int i = 0; i < D; ++i) {
    const double q = std::clamp(p[i], f.lo[i], f.hi[i]);
    s += (p[i] - q) * (p[i] - q);
  }
  return s;
}

// Squared distance from a point to an axis-aligned box (for BVH pruning).
template <int D>
inline double point_aabb_dist2(const P<D>& p, const P<D>& lo, const P<D>& hi) {
  double s = 0;
  for (int i = 0; i < D; ++i) {
    const double d = p[i] < lo[i] ? lo[i] - p[i] : (p[i] > hi[i] ? p[i] - hi[i] : 0.0);
    s += d * d;
  }
  return s;
}

}  // namespace hord::geom
