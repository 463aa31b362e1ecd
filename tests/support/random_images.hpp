// Smooth random label images for tests: realistic shapes with junctions, thin
// parts and holes, from thresholded random balls.
#pragma once
#include <random>

#include "hord/image.hpp"

namespace hord::test {

// An n^3 image where each voxel takes the label of the ball (of `count`, with
// random centres and radii base + U(0, n)/4) it is deepest in relative to the
// radius, labels 1..labels in turn, and 0 outside every ball.
Image3 random_balls(std::mt19937& rng, int n, int labels, int count = 6, double base = 2.0);

}  // namespace hord::test
