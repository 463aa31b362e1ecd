#include "support/mesh_guarantees.hpp"

#include <gtest/gtest.h>

#include <iostream>

#include "hord/mesher.hpp"

namespace hord::test {

template <int D>
void expect_mesh_guarantees(const LabelImage<D>& im, double h, double angle, bool decimate, const std::string& what,
                            double max_ratio, const std::function<void(const Mesh<D>&)>& also) {
  MeshOptions o;
  o.h_im = o.h_mi = h;
  o.angle = angle;
  o.decimate = decimate;
  auto r = make_mesh(im, o);
  ASSERT_TRUE(r.ok()) << what << ": " << r.error();
  ASSERT_TRUE(r->verification.has_value());
  const auto& v = *r->verification;
  std::string failures;
  for (std::size_t i = 0; i < v.failures.size() && i < 20; ++i) failures += v.failures[i] + "\n";
  const std::string setting = what + " H=" + std::to_string(h) + " angle=" + std::to_string(angle) + (decimate ? "" : " (fill)");
  EXPECT_TRUE(v.passed()) << setting << "\n" << failures;
  EXPECT_TRUE(v.validity.valid()) << setting;
  EXPECT_TRUE(v.topology_mismatches.empty()) << setting;
  const double fill_bound = D == 3 ? 35.26 : 45.0 - 1e-9;
  EXPECT_GE(v.quality.min_angle, decimate ? angle : fill_bound) << setting;
  EXPECT_EQ(v.mesh_topology.materials.size(), v.image_topology.materials.size()) << setting << ": a label was dropped";
  if (decimate) {
    EXPECT_LE(static_cast<double>(r->mesh.cells.size()), max_ratio * static_cast<double>(r->filled_cells))
        << setting << ": " << r->mesh.cells.size() << " of " << r->filled_cells;
  }
  std::cout << setting << ": filled " << r->filled_cells << ", output " << r->mesh.cells.size() << " cells, min angle "
            << v.quality.min_angle << ", h(M,I) <= " << v.fidelity.worst_mesh_to_image.hi << ", h(I,M) <= "
            << v.fidelity.worst_image_to_mesh.hi << "\n";
  if (also) also(r->mesh);
}

template void expect_mesh_guarantees(const LabelImage<2>&, double, double, bool, const std::string&, double,
                                     const std::function<void(const Mesh<2>&)>&);
template void expect_mesh_guarantees(const LabelImage<3>&, double, double, bool, const std::string&, double,
                                     const std::function<void(const Mesh<3>&)>&);

}  // namespace hord::test
