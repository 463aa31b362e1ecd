// hord mesh on an image, then every guarantee asserted on its built-in
// verification (hord check): passed, valid, topology equal, angle bound (the
// fill's stencil bound when not decimated), no label dropped, and with
// decimation at most max_ratio of the filled mesh's cells. Prints one line.
// `also`, when set, is called with the mesh for further assertions (so that a
// test on a costly image meshes it once).
#pragma once
#include <functional>
#include <string>

#include "hord/image.hpp"
#include "hord/mesh.hpp"

namespace hord::test {

template <int D>
void expect_mesh_guarantees(const LabelImage<D>& image, double h, double angle, bool decimate, const std::string& what,
                            double max_ratio = 1.0, const std::function<void(const Mesh<D>&)>& also = {});

}  // namespace hord::test
