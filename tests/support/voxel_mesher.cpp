#include "voxel_mesher.hpp"

#include <algorithm>
#include <numeric>

namespace hord::test {

namespace {
template <int D>
double orient(const Vec<D>& a, const Vec<D>& b, const Vec<D>& c, const Vec<D>& d) {
  if constexpr (D == 3) {
    const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
    const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
    return ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
  } else {
    (void)d;
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
  }
}
}  // namespace

template <int D>
Mesh<D> voxel_mesh(const LabelImage<D>& image, Label background) {
  Mesh<D> mesh;
  mesh.frame = image.frame;
  IVec<D> cdims{};
  std::int64_t ncorners = 1;
  for (int a = 0; a < D; ++a) cdims[a] = image.dims[a] + 1, ncorners *= cdims[a];
  std::vector<std::int32_t> corner_id(static_cast<std::size_t>(ncorners), -1);
  auto corner = [&](const IVec<D>& c) {
    std::int64_t k = c[D - 1];
    for (int a = D - 2; a >= 0; --a) k = k * cdims[a] + c[a];
    auto& id = corner_id[static_cast<std::size_t>(k)];
    if (id < 0) {
      id = static_cast<std::int32_t>(mesh.points.size());
      Vec<D> idx{};
      for (int a = 0; a < D; ++a) idx[a] = static_cast<double>(c[a]) - 0.5;
      mesh.points.push_back(image.frame.to_world(idx));
    }
    return id;
  };
  // Kuhn simplices: paths 0 -> e_p0 -> e_p0+e_p1 -> ... -> (1,..,1).
  std::array<int, D> perm{};
  std::iota(perm.begin(), perm.end(), 0);
  std::vector<std::array<int, D>> perms;
  do perms.push_back(perm);
  while (std::next_permutation(perm.begin(), perm.end()));

  IVec<D> i{};
  const std::int64_t n = image.size();
  for (std::int64_t k = 0; k < n; ++k) {
    std::int64_t r = k;
    for (int a = 0; a < D; ++a) i[a] = r % image.dims[a], r /= image.dims[a];
    const Label l = image.labels[static_cast<std::size_t>(k)];
    if (l == background) continue;
    for (const auto& p : perms) {
      std::array<std::int32_t, D + 1> cell{};
      IVec<D> c = i;
      cell[0] = corner(c);
      for (int s = 0; s < D; ++s) {
        c[p[s]] += 1;
        cell[s + 1] = corner(c);
      }
      const auto& P = mesh.points;
      if (orient<D>(P[cell[0]], P[cell[1]], P[cell[2]], P[cell[D]]) < 0) std::swap(cell[0], cell[1]);
      mesh.cells.push_back(cell);
      mesh.labels.push_back(l);
    }
  }
  return mesh;
}

template Mesh<2> voxel_mesh(const LabelImage<2>&, Label);
template Mesh<3> voxel_mesh(const LabelImage<3>&, Label);

}  // namespace hord::test
