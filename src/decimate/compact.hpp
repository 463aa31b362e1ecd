// The mesh left after decimation: the living cells, renumbered points (in
// order of first use, so the result is deterministic).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "hord/image.hpp"

namespace hord::decimate {

template <class P, std::size_t N>
void compact_cells(const std::vector<P>& pts, const std::vector<std::array<std::int32_t, N>>& cells,
                   const std::vector<char>& alive, const std::vector<std::int32_t>& lab, std::vector<P>& out_pts,
                   std::vector<std::array<std::int32_t, N>>& out_cells, std::vector<Label>& out_labels) {
  std::vector<std::int32_t> remap(pts.size(), -1);
  out_pts.clear(), out_cells.clear(), out_labels.clear();
  for (std::size_t t = 0; t < cells.size(); ++t) {
    if (!alive[t]) continue;
    std::array<std::int32_t, N> c{};
    for (std::size_t k = 0; k < N; ++k) {
      const auto v = static_cast<std::size_t>(cells[t][k]);
      if (remap[v] < 0) remap[v] = static_cast<std::int32_t>(out_pts.size()), out_pts.push_back(pts[v]);
      c[k] = remap[v];
    }
    out_cells.push_back(c);
    out_labels.push_back(static_cast<Label>(lab[t]));
  }
}

}  // namespace hord::decimate
