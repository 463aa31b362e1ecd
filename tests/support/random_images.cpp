#include "support/random_images.hpp"

#include <array>
#include <cmath>
#include <vector>

namespace hord::test {

Image3 random_balls(std::mt19937& rng, int n, int labels, int count, double base) {
  std::uniform_real_distribution<double> u(0, n);
  std::vector<std::array<double, 4>> balls(static_cast<std::size_t>(count));
  for (auto& b : balls) b = {u(rng), u(rng), u(rng), base + u(rng) / 4};
  Image3 im;
  im.dims = {n, n, n};
  im.labels.resize(static_cast<std::size_t>(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        Label best = 0;
        double bv = 1.0;
        for (std::size_t k = 0; k < balls.size(); ++k) {
          const auto& b = balls[k];
          const double d = std::hypot(x - b[0], y - b[1], z - b[2]) / b[3];
          if (d < bv) bv = d, best = static_cast<Label>(1 + k % static_cast<std::size_t>(labels));
        }
        im.labels[static_cast<std::size_t>(x + n * (y + n * z))] = best;
      }
  return im;
}

}  // namespace hord::test
