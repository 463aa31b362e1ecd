// write_label_image: validation, then NIfTI (through ITK) or INR by extension,
// always through a temporary file renamed into place.
#include <cmath>

#include <fmt/format.h>

#include "hord/atomic_file.hpp"
#include "hord/image_io.hpp"
#include "io/image_io_internal.hpp"

namespace hord {
namespace {

template <int D>
void check_writable(const LabelImage<D>& image) {
  std::int64_t n = 1;
  for (int a = 0; a < D; ++a) {
    if (image.dims[a] <= 0) throw Failure(fmt::format("cannot write an image of size {} along axis {}", image.dims[a], a));
    n *= image.dims[a];
  }
  if (static_cast<std::int64_t>(image.labels.size()) != n)
    throw Failure(fmt::format("cannot write: image has {} labels for {} voxels", image.labels.size(), n));
  for (int a = 0; a < D; ++a) {
    if (!(std::isfinite(image.frame.spacing[a]) && image.frame.spacing[a] > 0))
      throw Failure(fmt::format("cannot write: voxel spacing {} along axis {} is not finite and > 0",
                                io::value_text(image.frame.spacing[a]), a));
    if (!std::isfinite(image.frame.origin[a])) throw Failure("cannot write: origin is not finite");
  }
  // NIfTI (qform) can only represent rotations and reflections; INR none.
  const auto& m = image.frame.direction;
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j) {
      double dot = 0;
      for (int r = 0; r < D; ++r) dot += m[r * D + i] * m[r * D + j];
      if (!(std::abs(dot - (i == j ? 1.0 : 0.0)) <= 1e-6))
        throw Failure("cannot write: direction matrix is not orthonormal");
    }
}

}  // namespace

template <int D>
Result<void> write_label_image(const LabelImage<D>& image, const std::string& path) {
  const std::string ext = io::image_extension(path);
  Result<void> r = catch_failure(path, [&] { check_writable(image); });
  if (!r) return r;
  if (ext == ".nii" || ext == ".nii.gz") {
    // ITK picks compression from the name (and wants it lower case): the
    // temporary ends in the lower-cased extension.
    r = write_atomically(
        path, [&](const std::string& tmp) -> Result<void> {
          io::itk_write_nifti(image, tmp);
          return {};
        },
        ext);
  } else if (ext == ".inr" || ext == ".inr.gz") {
    if constexpr (D == 2) {
      return Error{path + ": INR files are 3D; write a 2D image as NIfTI (.nii, .nii.gz)"};
    } else {
      r = write_atomically(path, [&](const std::string& tmp) -> Result<void> {
        io::write_inr(image, tmp, ext == ".inr.gz");
        return {};
      });
    }
  } else {
    return Error{path + ": cannot write label images in this format" +
                 (ext.empty() ? std::string() : " ('" + ext + "')") +
                 "; supported: NIfTI (.nii, .nii.gz), INR (.inr, .inr.gz)"};
  }
  if (!r) return Error{io::one_line(r.error())};
  return r;
}

template Result<void> write_label_image<2>(const LabelImage<2>&, const std::string&);
template Result<void> write_label_image<3>(const LabelImage<3>&, const std::string&);

}  // namespace hord
