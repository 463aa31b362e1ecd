// An image refined by an integer factor: each voxel becomes k x k x k voxels
// of the same label (nearest neighbour), for scaling benchmarks on real data.
#pragma once
#include "hord/image.hpp"

namespace hord::test {

// Dims times k, spacing / k, the same direction; the origin moves so that the
// k^3 new voxels tile the old voxel's cube exactly (the image box and every
// label's region stay where they were in the world). Voxel j of the result
// carries the label of voxel floor(j / k). k >= 1 (k = 1 is a copy).
Image3 upsample(const Image3& image, int k);

}  // namespace hord::test
