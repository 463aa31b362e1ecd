#include <algorithm>
#include <cmath>

#include "hord/image.hpp"

namespace hord {

template <int D>
Frame<D> Frame<D>::identity() {
  Frame f;
  f.origin.fill(0.0);
  f.spacing.fill(1.0);
  f.direction.fill(0.0);
  for (int a = 0; a < D; ++a) f.direction[a * D + a] = 1.0;
  return f;
}

template <int D>
Vec<D> Frame<D>::to_world(const Vec<D>& index) const {
  Vec<D> w = origin;
  for (int r = 0; r < D; ++r)
    for (int c = 0; c < D; ++c) w[r] += direction[r * D + c] * spacing[c] * index[c];
  return w;
}

namespace {
// Solves M x = b for small D by Gaussian elimination with partial pivoting.
template <int D>
Vec<D> solve(std::array<double, D * D> m, Vec<D> b) {
  for (int c = 0; c < D; ++c) {
    int p = c;
    for (int r = c + 1; r < D; ++r)
      if (std::abs(m[r * D + c]) > std::abs(m[p * D + c])) p = r;
    if (p != c) {
      for (int k = 0; k < D; ++k) std::swap(m[c * D + k], m[p * D + k]);
      std::swap(b[c], b[p]);
    }
    for (int r = c + 1; r < D; ++r) {
      const double f = m[r * D + c] / m[c * D + c];
      for (int k = c; k < D; ++k) m[r * D + k] -= f * m[c * D + k];
      b[r] -= f * b[c];
    }
  }
  Vec<D> x{};
  for (int r = D - 1; r >= 0; --r) {
    double s = b[r];
    for (int k = r + 1; k < D; ++k) s -= m[r * D + k] * x[k];
    x[r] = s / m[r * D + r];
  }
  return x;
}
}  // namespace

template <int D>
Vec<D> Frame<D>::to_index(const Vec<D>& world) const {
  if (direction_is_identity()) {
    Vec<D> i{};
    for (int a = 0; a < D; ++a) i[a] = (world[a] - origin[a]) / spacing[a];
    return i;
  }
  std::array<double, D * D> m{};
  for (int r = 0; r < D; ++r)
    for (int c = 0; c < D; ++c) m[r * D + c] = direction[r * D + c] * spacing[c];
  Vec<D> b{};
  for (int a = 0; a < D; ++a) b[a] = world[a] - origin[a];
  return solve<D>(m, b);
}

template <int D>
bool Frame<D>::direction_is_identity() const {
  for (int r = 0; r < D; ++r)
    for (int c = 0; c < D; ++c)
      if (direction[r * D + c] != (r == c ? 1.0 : 0.0)) return false;
  return true;
}

template <int D>
double Frame<D>::min_spacing() const {
  return *std::min_element(spacing.begin(), spacing.end());
}

template <int D>
bool Frame<D>::isotropic(double rel_tol) const {
  const double lo = min_spacing();
  for (double s : spacing)
    if (s - lo > rel_tol * lo) return false;
  return true;
}

template struct Frame<2>;
template struct Frame<3>;

}  // namespace hord
