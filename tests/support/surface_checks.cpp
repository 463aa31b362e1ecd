#include "surface_checks.hpp"

#include <gtest/gtest.h>

#include <iostream>
#include "hord/surface.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "check/boundary_elements.hpp"
#include "check/complex_invariants.hpp"
#include "check/fidelity_reference.hpp"
#include "check/hausdorff.hpp"
#include "check/validity.hpp"
#include "hord/iso_grid.hpp"
#include "hord/topology.hpp"

namespace hord::test {

std::string SurfaceCheck::summary() const {
  std::string s = fmt::format("open edges {}, degenerate {}, h(M,I) {:.4f}, h(I,M) {:.4f}", open_edges, degenerate, h_mi, h_im);
  for (const auto& m : topology_mismatches) s += "\n  " + m;
  return s;
}

SurfaceCheck check_surface(const Image3& image, const InterfaceMesh<3>& S, Label background, double tol) {
  SurfaceCheck r;
  const IsoGrid<3> iso = make_iso_grid(image);
  std::vector<Vec<3>> u(S.points.size());
  std::vector<std::array<std::int64_t, 3>> iu(S.points.size());
  bool lattice = true;
  for (std::size_t i = 0; i < u.size(); ++i) {
    u[i] = iso.world_to_u(S.points[i]);
    for (auto& x : u[i]) {
      const double y = std::round(x * 1024.0) / 1024.0;
      lattice &= std::abs(x - y) < 1e-6;
      x = y;
    }
    for (int a = 0; a < 3; ++a) iu[i][a] = std::llround(u[i][a] * detail::kPredicateScale);
  }
  // Watertight: for each material, its boundary triangles oriented out of it
  // use every edge as often in one direction as in the other.
  std::map<std::tuple<std::int32_t, std::int32_t, std::int32_t>, int> use;  // (material, a, b) -> count a->b minus b->a
  std::vector<detail::MeshFacet<3>> facets;
  for (std::size_t t = 0; t < S.facets.size(); ++t) {
    const auto& f = S.facets[t];
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) ++r.degenerate;
    for (int side = 0; side < 2; ++side) {
      const std::int32_t l = S.sides[t][static_cast<std::size_t>(side)];
      if (l == background) continue;
      // Oriented from sides[0] into sides[1]: outward for sides[0].
      std::array<std::int32_t, 3> v = f;
      if (side == 1) std::swap(v[1], v[2]);
      for (int k = 0; k < 3; ++k) {
        const std::int32_t a = v[static_cast<std::size_t>(k)], b = v[static_cast<std::size_t>((k + 1) % 3)];
        if (a < b) ++use[{l, a, b}];
        else --use[{l, b, a}];
      }
      facets.push_back({l, S.sides[t][static_cast<std::size_t>(1 - side)], f});
    }
  }
  for (const auto& [k, c] : use) r.open_edges += c != 0;
  // Fidelity with the check's engine.
  // Against the native voxels, as the mesher certifies.
  const auto ref = detail::fidelity_reference(iso, background, true);
  detail::HausdorffInput<3> in;
  in.grid = &ref.grid;
  in.scale = ref.scale;
  in.faces = &ref.faces;
  in.points = &u;
  in.facets = &facets;
  in.ipoints = &iu;
  in.pair_slack = lattice ? 0.0 : 2e-6;
  in.background = background;
  in.tolerance = tol;
  r.fidelity = detail::hausdorff_per_material(in);
  for (const auto& m : r.fidelity) {
    if (m.mesh_to_image.defined) r.h_mi = std::max(r.h_mi, m.mesh_to_image.infinite ? 1e300 : m.mesh_to_image.hi);
    if (m.image_to_mesh.defined) r.h_im = std::max(r.h_im, m.image_to_mesh.infinite ? 1e300 : m.image_to_mesh.hi);
  }
  // Topology of interfaces and material boundaries.
  const TopologyInvariants it = image_topology(iso, background);
  std::map<std::pair<std::int32_t, std::int32_t>, std::int32_t> group;
  std::vector<detail::GroupedCell<3>> cells;
  std::int32_t ng = 0;
  auto gid = [&](std::int32_t a, std::int32_t b) {
    auto [x, fresh] = group.emplace(std::make_pair(a, b), ng);
    if (fresh) ++ng;
    return x->second;
  };
  for (std::size_t t = 0; t < S.facets.size(); ++t) {
    const auto& f = S.facets[t];
    const std::int32_t a = S.sides[t][0], b = S.sides[t][1];
    std::array<std::int64_t, 3> v{f[0], f[1], f[2]};
    cells.push_back({gid(std::min(a, b), std::max(a, b)), v});
    for (std::int32_t l : {a, b})
      if (l != background) cells.push_back({gid(-1, l), v});  // (-1, l): boundary of l
  }
  const auto inv = detail::complex_invariants<3>(std::move(cells), ng);
  auto describe = [](const ComplexInvariants& c) { return fmt::format("χ [{}]", fmt::join(c.euler, " ")); };
  std::map<std::pair<std::int32_t, std::int32_t>, ComplexInvariants> mesh_inv, image_inv;
  for (const auto& [k, g] : group) mesh_inv[k] = inv[static_cast<std::size_t>(g)];
  for (const auto& x : it.interfaces) image_inv[{x.a, x.b}] = x.complex;
  for (const auto& m : it.materials) image_inv[{-1, m.label}] = m.boundary;
  for (const auto& [k, c] : image_inv) {
    const auto jt = mesh_inv.find(k);
    const std::string what = k.first < 0 ? fmt::format("boundary of {}", k.second) : fmt::format("interface {}|{}", k.first, k.second);
    if (jt == mesh_inv.end()) r.topology_mismatches.push_back(what + ": missing in the surface");
    else if (!(jt->second == c)) r.topology_mismatches.push_back(fmt::format("{}: image {}, surface {}", what, describe(c), describe(jt->second)));
  }
  for (const auto& [k, c] : mesh_inv)
    if (!image_inv.count(k)) r.topology_mismatches.push_back(fmt::format("{}|{}: only in the surface", k.first, k.second));
  return r;
}

void expect_surface_good(const Image3& im, double h, const std::string& what, bool print) {
  SurfaceOptions o;
  o.h_im = o.h_mi = h;
  auto r = make_surface(im, o);
  ASSERT_TRUE(r.ok()) << what << ": " << r.error();
  const auto c = check_surface(im, r->surface);
  EXPECT_TRUE(c.ok(h, 0.01)) << what << " H=" << h << ": " << c.summary();
  if (print)
    std::cout << what << " H=" << h << ": " << r->octree.leaves << " leaves, " << r->surface.facets.size()
              << " triangles, h(M,I) <= " << c.h_mi << ", h(I,M) <= " << c.h_im << "\n";
}

}  // namespace hord::test
