// Reading and writing label images.
//
// Readers: NIfTI (.nii, .nii.gz), NRRD (.nrrd, .nhdr), MetaImage (.mha, .mhd),
// PNG and TIFF (2D; a multi-page TIFF is 3D) through ITK; CGAL's INR (.inr,
// .inr.gz) by a small reader of our own. Extensions are matched ignoring case.
// Integer-valued images (any integer type, or floats holding integers) are
// accepted when every value lies in 0..65535; anything else is an error
// naming the file and the problem. Vector images are refused, except RGB(A)
// images whose colour channels are equal everywhere (and alpha opaque), which
// are read as grey. Palette (indexed) PNG/TIFF images give their indices.
//
// Geometry is ITK's (see image.hpp): for NIfTI this means the file's RAS
// coordinates are reported as LPS (x and y negated), as in 3D Slicer and
// ParaView. INR has no direction (always axis-aligned); its origin is CGAL's
// TX/TY/TZ (XO/YO/ZO are used only when TX..TZ are absent).
//
// Every error is one line starting with the path: "path: what went wrong".
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "hord/error.hpp"
#include "hord/image.hpp"
#include "hord/nifti_frame.hpp"

namespace hord {

using AnyImage = std::variant<Image2, Image3>;

// Which of a NIfTI file's transforms gives the frame (see nifti_frame.hpp):
// ITK's choice (the default), or the qform or the sform, which must be set.
enum class NiftiFrame { Itk, Qform, Sform };

struct ImageReadOptions {
  // Refuse images with more voxels than this (protects against absurd headers).
  std::int64_t max_voxels = std::int64_t(1) << 31;
  // Anything but Itk is an error for files that are not NIfTI.
  NiftiFrame nifti_frame = NiftiFrame::Itk;
};

// What a read found out besides the image.
struct ImageReadInfo {
  std::optional<NiftiTransforms> nifti;  // NIfTI-1 files: both transforms of the header
  // The header transform the frame comes from: "qform", "sform", or "" (not
  // NIfTI, neither set, or ITK's frame matches neither).
  std::string frame_source;
  // One line, non-empty when a NIfTI file's qform and sform are both set and
  // disagree and the caller left the choice to ITK: what was used and how far
  // apart the two are. Callers print it (the library never does).
  std::string warning;
};

// Reads a label image; its dimension (2 or 3) is the file's. Trailing axes of
// size 1 beyond the third are dropped; a genuine 4th axis is an error.
Result<AnyImage> read_label_image(const std::string& path, const ImageReadOptions& options = {},
                                  ImageReadInfo* info = nullptr);

// "qform" / "sform" -> NiftiFrame (the --nifti-frame values); anything else an error.
Result<NiftiFrame> parse_nifti_frame(const std::string& name);

// Same, but requires a 3D image (a 2D image is an error).
Result<Image3> read_label_image_3d(const std::string& path, const ImageReadOptions& options = {});

// Writes a label image as NIfTI (.nii, .nii.gz, via ITK) or INR (.inr, .inr.gz),
// chosen by the extension. Labels are stored as uint8 when they fit, else uint16.
// The file appears atomically (written under a temporary name, then renamed).
// NIfTI keeps origin, spacing and direction as float32: they read back exactly
// only when float-representable. INR keeps them exactly but is 3D only and
// cannot store a direction other than the identity (both are errors). The
// direction must be orthonormal.
template <int D>
Result<void> write_label_image(const LabelImage<D>& image, const std::string& path);

}  // namespace hord
