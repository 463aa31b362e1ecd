// A box of a 3D label image, keeping its world frame (for real-data tests on
// parts of aal and liver), and the box around a label.
#pragma once
#include "hord/image.hpp"

namespace hord::test {

// Voxels lo .. lo + size - 1; the crop's voxel 0 sits where voxel lo was.
Image3 crop(const Image3& image, IVec<3> lo, IVec<3> size);

// The crop around every voxel of `label`, grown by `margin` voxels (clipped).
Image3 crop_around(const Image3& image, Label label, std::int64_t margin);

}  // namespace hord::test
