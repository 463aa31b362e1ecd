#include "support/crop.hpp"

#include <algorithm>
#include <stdexcept>

namespace hord::test {

Image3 crop(const Image3& im, IVec<3> lo, IVec<3> size) {
  Image3 out;
  out.dims = size;
  out.frame = im.frame;
  Vec<3> o{};
  for (int a = 0; a < 3; ++a) o[a] = static_cast<double>(lo[a]);
  out.frame.origin = im.frame.to_world(o);
  out.labels.resize(static_cast<std::size_t>(size[0] * size[1] * size[2]));
  std::size_t k = 0;
  for (std::int64_t z = 0; z < size[2]; ++z)
    for (std::int64_t y = 0; y < size[1]; ++y)
      for (std::int64_t x = 0; x < size[0]; ++x) out.labels[k++] = im.at({lo[0] + x, lo[1] + y, lo[2] + z});
  return out;
}

Image3 crop_around(const Image3& im, Label label, std::int64_t margin) {
  IVec<3> lo{}, hi{};
  bool found = false;
  for (std::int64_t z = 0; z < im.dims[2]; ++z)
    for (std::int64_t y = 0; y < im.dims[1]; ++y)
      for (std::int64_t x = 0; x < im.dims[0]; ++x)
        if (im.at({x, y, z}) == label) {
          if (!found) lo = hi = {x, y, z};
          found = true;
          lo = {std::min(lo[0], x), std::min(lo[1], y), std::min(lo[2], z)};
          hi = {std::max(hi[0], x), std::max(hi[1], y), std::max(hi[2], z)};
        }
  if (!found) throw std::runtime_error("crop_around: label not in the image");
  IVec<3> start{}, size{};
  for (int a = 0; a < 3; ++a) {
    start[a] = std::max<std::int64_t>(0, lo[a] - margin);
    size[a] = std::min<std::int64_t>(im.dims[a], hi[a] + margin + 1) - start[a];
  }
  return crop(im, start, size);
}

}  // namespace hord::test
