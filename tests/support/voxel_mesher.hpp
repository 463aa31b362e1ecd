// Reference voxel mesher for tests: every non-background voxel becomes the 6
// Kuhn tetrahedra of its cube (3D) or 2 triangles of its square (2D). All cubes
// are split along the same main diagonal, so neighbours conform. Points sit on
// voxel corners (index coordinates i - ½), in world coordinates.
#pragma once
#include "hord/image.hpp"
#include "hord/mesh.hpp"

namespace hord::test {

template <int D>
Mesh<D> voxel_mesh(const LabelImage<D>& image, Label background = 0);

}  // namespace hord::test
