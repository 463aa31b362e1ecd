#include "check/pixel_invariants.hpp"

#include <algorithm>

#include "check/complex_invariants.hpp"

namespace hord::detail {

std::vector<ComplexInvariants> pixel_invariants(const std::vector<std::int32_t>& group, std::int32_t nu, std::int32_t nv,
                                                std::int32_t num_groups) {
  std::vector<ComplexInvariants> out(static_cast<std::size_t>(num_groups));
  const std::size_t n = static_cast<std::size_t>(nu) * static_cast<std::size_t>(nv);
  auto gr = [&](std::int32_t u, std::int32_t v) {
    return u < 0 || v < 0 || u >= nu || v >= nv ? -1 : group[static_cast<std::size_t>(u + nu * v)];
  };
  auto at = [&](std::int32_t u, std::int32_t v) { return u + nu * v; };
  // Components: closed pixels of one group touching along an edge or at a corner.
  UnionFind uf(n);
  for (std::int32_t v = 0; v < nv; ++v)
    for (std::int32_t u = 0; u < nu; ++u) {
      const std::int32_t g = gr(u, v);
      if (g < 0) continue;
      if (gr(u + 1, v) == g) uf.unite(at(u, v), at(u + 1, v));
      if (gr(u - 1, v + 1) == g) uf.unite(at(u, v), at(u - 1, v + 1));
      if (gr(u, v + 1) == g) uf.unite(at(u, v), at(u, v + 1));
      if (gr(u + 1, v + 1) == g) uf.unite(at(u, v), at(u + 1, v + 1));
    }
  // χ per component root: +1 per pixel, −1 per edge, +1 per vertex of the
  // group's closed union. An edge or a vertex belongs to the component of any
  // of its pixels of that group: they touch there, so they share a component.
  std::vector<std::int64_t> chi(n, 0);
  auto add = [&](std::int32_t u, std::int32_t v, std::int64_t d) { chi[static_cast<std::size_t>(uf.find(at(u, v)))] += d; };
  for (std::int32_t v = 0; v < nv; ++v)
    for (std::int32_t u = 0; u < nu; ++u)
      if (gr(u, v) >= 0) add(u, v, 1);
  // Edges along u, between the pixels below (v-1) and above (v); along v, left (u-1) and right (u).
  for (std::int32_t v = 0; v <= nv; ++v)
    for (std::int32_t u = 0; u < nu; ++u) {
      const std::int32_t g0 = gr(u, v - 1), g1 = gr(u, v);
      if (g0 >= 0) add(u, v - 1, -1);
      if (g1 >= 0 && g1 != g0) add(u, v, -1);
    }
  for (std::int32_t v = 0; v < nv; ++v)
    for (std::int32_t u = 0; u <= nu; ++u) {
      const std::int32_t g0 = gr(u - 1, v), g1 = gr(u, v);
      if (g0 >= 0) add(u - 1, v, -1);
      if (g1 >= 0 && g1 != g0) add(u, v, -1);
    }
  // Vertices: once per distinct group among the four pixels around them.
  for (std::int32_t v = 0; v <= nv; ++v)
    for (std::int32_t u = 0; u <= nu; ++u) {
      const std::int32_t pu[4] = {u - 1, u, u - 1, u}, pv[4] = {v - 1, v - 1, v, v};
      std::int32_t seen[4];
      int m = 0;
      for (int k = 0; k < 4; ++k) {
        const std::int32_t g = gr(pu[k], pv[k]);
        if (g < 0 || std::find(seen, seen + m, g) != seen + m) continue;
        seen[m++] = g;
        add(pu[k], pv[k], 1);
      }
    }
  for (std::size_t k = 0; k < n; ++k) {
    const std::int32_t g = group[k];
    if (g >= 0 && uf.find(static_cast<std::int32_t>(k)) == static_cast<std::int32_t>(k))
      out[static_cast<std::size_t>(g)].euler.push_back(chi[k]);
  }
  for (auto& o : out) std::sort(o.euler.begin(), o.euler.end());
  return out;
}

}  // namespace hord::detail
