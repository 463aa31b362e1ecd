// One slice of a 3D label image as a 2D image (`--slice z=K`).
#pragma once
#include <string>

#include "hord/error.hpp"
#include "hord/image.hpp"
#include "hord/image_io.hpp"

namespace hord {

// The plane index[axis] = index of `image`. The 2D axes are the other two index
// axes in order; the 2D frame is the 3D frame's rows and columns of those axes
// (origin moved to the slice), so the 2D world coordinates are the 3D ones
// with the slice axis's world coordinate dropped. Requires the slice axis to
// be a world axis (the direction matrix maps it onto one); otherwise, or with
// an index out of range, an error.
Result<Image2> extract_slice(const Image3& image, int axis, std::int64_t index);

// Parses "x=K", "y=K" or "z=K" (axis 0, 1, 2 of the image's index space).
Result<std::pair<int, std::int64_t>> parse_slice(const std::string& spec);

// parse_slice then extract_slice; a 2D image is an error.
Result<Image2> slice_from_spec(const AnyImage& image, const std::string& spec);

}  // namespace hord
