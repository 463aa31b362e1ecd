#include "hord/slice.hpp"

#include <fmt/format.h>

#include <cmath>

namespace hord {

Result<Image2> extract_slice(const Image3& im, int axis, std::int64_t index) {
  if (axis < 0 || axis > 2) return Error{"slice: axis must be x, y or z"};
  if (index < 0 || index >= im.dims[axis])
    return Error{fmt::format("slice: index {} is outside 0..{} along {}", index, im.dims[axis] - 1, "xyz"[axis])};
  const int a = axis == 0 ? 1 : 0, b = axis == 2 ? 1 : 2;  // kept index axes
  // The world row the slice axis maps onto; the kept axes must not move along it.
  int row = -1;
  for (int r = 0; r < 3; ++r)
    if (std::abs(im.frame.direction[r * 3 + axis]) > 1 - 1e-9) row = r;
  if (row < 0) return Error{"slice: the image's slice axis is oblique to the world axes; cannot drop it"};
  int rows[2], k = 0;
  for (int r = 0; r < 3; ++r)
    if (r != row) rows[k++] = r;
  Image2 out;
  out.dims = {im.dims[a], im.dims[b]};
  Vec<3> idx{0, 0, 0};
  idx[axis] = static_cast<double>(index);
  const Vec<3> o = im.frame.to_world(idx);
  out.frame.origin = {o[rows[0]], o[rows[1]]};
  out.frame.spacing = {im.frame.spacing[a], im.frame.spacing[b]};
  out.frame.direction = {im.frame.direction[rows[0] * 3 + a], im.frame.direction[rows[0] * 3 + b],
                         im.frame.direction[rows[1] * 3 + a], im.frame.direction[rows[1] * 3 + b]};
  out.labels.resize(static_cast<std::size_t>(out.dims[0] * out.dims[1]));
  std::size_t n = 0;
  for (std::int64_t j = 0; j < out.dims[1]; ++j)
    for (std::int64_t i = 0; i < out.dims[0]; ++i) {
      IVec<3> p{};
      p[axis] = index, p[a] = i, p[b] = j;
      out.labels[n++] = im.at(p);
    }
  return out;
}

Result<std::pair<int, std::int64_t>> parse_slice(const std::string& spec) {
  if (spec.size() < 3 || spec[1] != '=' || (spec[0] != 'x' && spec[0] != 'y' && spec[0] != 'z'))
    return Error{fmt::format("--slice {}: expected x=K, y=K or z=K", spec)};
  std::size_t used = 0;
  long long k = 0;
  try {
    k = std::stoll(spec.substr(2), &used);
  } catch (...) {
    used = 0;
  }
  if (used != spec.size() - 2) return Error{fmt::format("--slice {}: K must be an integer", spec)};
  return std::pair<int, std::int64_t>{spec[0] - 'x', static_cast<std::int64_t>(k)};
}

Result<Image2> slice_from_spec(const AnyImage& image, const std::string& spec) {
  if (!std::holds_alternative<Image3>(image)) return Error{"--slice needs a 3D image"};
  auto p = parse_slice(spec);
  if (!p) return Error{p.error()};
  return extract_slice(std::get<Image3>(image), p->first, p->second);
}

int single_slice_axis(const Image3& image) {
  int axis = -1, thin = 0;
  for (int a = 0; a < 3; ++a)
    if (image.dims[a] == 1) ++thin, axis = a;
  return thin == 1 ? axis : -1;
}

OneSlice as_one_slice(const Image3& image, const std::string& doing) {
  OneSlice out;
  const int axis = single_slice_axis(image);
  if (axis < 0) return out;
  const char name = "xyz"[axis];
  auto sl = extract_slice(image, axis, 0);
  if (!sl) {
    out.note = fmt::format("the image is one voxel thick along {} but that axis is oblique to the world axes: {} the "
                           "one-voxel slab in 3D", name, doing);
    return out;
  }
  out.image = std::move(*sl);
  out.note = fmt::format("the image is one voxel thick along {}: {} it in 2D as that slice (--3d: the one-voxel "
                         "slab in 3D)", name, doing);
  return out;
}

}  // namespace hord
