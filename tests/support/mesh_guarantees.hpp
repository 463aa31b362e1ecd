// hord mesh on an image, then every guarantee asserted on its built-in
// verification (hord check): passed, valid, topology equal, angle bound (the
// fill's stencil bound when not decimated), no label dropped, and with
// decimation at most max_ratio of the filled mesh's cells. Prints one line.
#pragma once
#include <string>

#include "hord/image.hpp"

namespace hord::test {

template <int D>
void expect_mesh_guarantees(const LabelImage<D>& image, double h, double angle, bool decimate, const std::string& what,
                            double max_ratio = 1.0);

}  // namespace hord::test
