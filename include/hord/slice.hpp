// One slice of a 3D label image as a 2D image (`--slice z=K`).
#pragma once
#include <optional>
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

// The axis along which a 3D image is one voxel thick when exactly one axis is
// (a 2D segmentation saved as N x M x 1), otherwise -1.
int single_slice_axis(const Image3& image);

// A one-slice 3D image seen as 2D (`hord mesh` and `hord check` without --3d):
// `image` is its slice (extract_slice, so the 2D world coordinates are the 3D
// ones with the thin axis's dropped) and `note` the one line saying so. For
// other images `image` is empty and `note` too, except when the thin axis is
// oblique to the world axes: then the slab stays 3D and `note` says why.
struct OneSlice {
  std::optional<Image2> image;
  std::string note;
};
// `doing` names what the caller does in the note ("meshing", "checking").
OneSlice as_one_slice(const Image3& image, const std::string& doing = "meshing");

}  // namespace hord
