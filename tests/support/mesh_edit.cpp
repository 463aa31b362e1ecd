#include "mesh_edit.hpp"

#include <limits>

namespace hord::test {

template <int D>
std::size_t cell_near(const Mesh<D>& m, const Vec<D>& p, std::int32_t label) {
  std::size_t best = 0;
  double bd = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < m.cells.size(); ++c) {
    if (label >= 0 && m.labels[c] != label) continue;
    Vec<D> ctr{};
    for (auto v : m.cells[c])
      for (int a = 0; a < D; ++a) ctr[a] += m.points[static_cast<std::size_t>(v)][a] / (D + 1);
    double d = 0;
    for (int a = 0; a < D; ++a) d += (ctr[a] - p[a]) * (ctr[a] - p[a]);
    if (d < bd) bd = d, best = c;
  }
  return best;
}

template std::size_t cell_near<2>(const Mesh<2>&, const Vec<2>&, std::int32_t);
template std::size_t cell_near<3>(const Mesh<3>&, const Vec<3>&, std::int32_t);

}  // namespace hord::test
