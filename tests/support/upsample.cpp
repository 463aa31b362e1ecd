#include "support/upsample.hpp"

#include <stdexcept>

namespace hord::test {

Image3 upsample(const Image3& im, int k) {
  if (k < 1) throw std::invalid_argument("upsample: factor must be >= 1");
  Image3 out;
  out.frame = im.frame;
  for (int a = 0; a < 3; ++a) {
    out.dims[a] = im.dims[a] * k;
    out.frame.spacing[a] = im.frame.spacing[a] / k;
  }
  // Old voxel 0 spans index -1/2 .. 1/2; its first sub-voxel's centre is at
  // old index -1/2 + 1/(2k) = -(k - 1) / (2k) along every axis.
  const double c = -static_cast<double>(k - 1) / (2.0 * k);
  out.frame.origin = im.frame.to_world({c, c, c});
  out.labels.resize(static_cast<std::size_t>(out.size()));
  std::size_t n = 0;
  for (std::int64_t z = 0; z < out.dims[2]; ++z)
    for (std::int64_t y = 0; y < out.dims[1]; ++y)
      for (std::int64_t x = 0; x < out.dims[0]; ++x) out.labels[n++] = im.at({x / k, y / k, z / k});
  return out;
}

}  // namespace hord::test
