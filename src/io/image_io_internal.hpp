// Internal pieces of label-image I/O shared by the ITK and INR code paths.
// Nothing here includes ITK, so the INR reader and the dispatcher stay ITK-free.
#pragma once
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "hord/error.hpp"
#include "hord/image_io.hpp"

namespace hord::io {

// "NIfTI (.nii, .nii.gz), NRRD (...), ..." for messages about unreadable files.
extern const char* const kSupportedReadFormats;

// Replaces line breaks and tabs by spaces and squeezes runs of blanks, so that
// every message we return is a single line (ITK descriptions are multi-line).
std::string one_line(const std::string& text);

// An ITK exception description made short and one line: no "itk::ERROR:
// Class(0x...)" prefix; of NRRD's chain of messages only the last (the cause).
std::string condense_itk_message(const std::string& description);

// Lower-cased file name extension as used for dispatch: ".nii.gz", ".inr.gz",
// ".nii", ... (double extension only for .gz), or "" when there is none.
std::string image_extension(const std::string& path);

// "4 x 5 x 6".
std::string dims_string(const std::vector<std::int64_t>& dims);

// Validates the sizes of an image *before* anything is allocated: every size
// must be > 0 and the product at most max_voxels. Throws Failure otherwise.
// Returns the voxel count.
std::int64_t checked_voxel_count(const std::vector<std::int64_t>& dims, std::int64_t max_voxels);

// "(i, j, k)": the index of voxel `linear` of an image with the given sizes.
std::string index_text(std::int64_t linear, const std::vector<std::int64_t>& dims);

// Throws Failure naming voxel `linear` of an image with the given sizes and the
// offending value (`text`, already formatted), with the reason for the type.
[[noreturn]] void throw_bad_label(std::int64_t linear, const std::vector<std::int64_t>& dims,
                                  const std::string& text, bool is_float);

// Returns the value formatted for a message (shortest round-trip form).
std::string value_text(double v);
std::string value_text(long long v);
std::string value_text(unsigned long long v);

// Converts n stored values to labels. Integers must lie in 0..65535; floats must
// moreover be integers (NaN and infinities are rejected). `first` is the linear
// index of src[0] in the whole image, used for the message.
template <class T>
void convert_to_labels(const T* src, std::size_t n, Label* dst, std::int64_t first,
                       const std::vector<std::int64_t>& dims) {
  static_assert(std::is_arithmetic_v<T>);
  for (std::size_t i = 0; i < n; ++i) {
    const T v = src[i];
    if constexpr (std::is_floating_point_v<T>) {
      // The comparison form also rejects NaN.
      if (!(v >= T(0) && v <= T(kMaxLabel) && std::floor(v) == v))
        throw_bad_label(first + static_cast<std::int64_t>(i), dims, value_text(static_cast<double>(v)), true);
    } else if constexpr (std::is_signed_v<T>) {
      if (v < 0 || static_cast<long long>(v) > kMaxLabel)
        throw_bad_label(first + static_cast<std::int64_t>(i), dims, value_text(static_cast<long long>(v)), false);
    } else if constexpr (sizeof(T) > sizeof(Label)) {
      if (v > static_cast<T>(kMaxLabel))
        throw_bad_label(first + static_cast<std::int64_t>(i), dims,
                        value_text(static_cast<unsigned long long>(v)), false);
    }
    dst[i] = static_cast<Label>(v);
  }
}

// --- INR (src/io/inr.cpp) --------------------------------------------------
Result<Image3> read_inr(const std::string& path, const ImageReadOptions& options);
// Writes `image` to `file` (plain, or gzip when `gzip`). Throws Failure.
void write_inr(const Image3& image, const std::string& file, bool gzip);

// --- Checks ITK does not make (src/io/prechecks.cpp) -----------------------
// Run before ITK reads the file. Each throws Failure for a broken file of its
// format and returns quietly for files that are not of its format.
// NIfTI-1: zero sizes, absurd sizes, data shorter than the header promises.
void nifti_precheck(const std::string& path, bool gzip, std::int64_t max_voxels);
// MetaImage: zero or absurd sizes, data (local or in the .raw file) shorter
// than the header implies. Returns the capacity (see below) of the data file
// when the header names one (nullopt: the data is in this file). Data split
// over several files (LIST, patterns) is refused.
std::optional<std::uintmax_t> metaimage_precheck(const std::string& path, std::int64_t max_voxels);
// TIFF: page directories or strips beyond the end of the file.
void tiff_precheck(const std::string& path);
// PNG: anything before the image data that would make libpng abort(), and
// sizes the file cannot hold.
void png_precheck(const std::string& path);
// NRRD: sizes (zero, absurd) and data far shorter than the header implies.
// Returns the capacity of a detached data file ("data file:"), as above.
std::optional<std::uintmax_t> nrrd_precheck(const std::string& path, std::int64_t max_voxels);

// Capacity: an upper bound on the voxel bytes a file of `file_bytes` bytes can
// deliver, even compressed (deflate expands at most ~1032:1). ITK's voxel
// buffer is allocated only when the image fits the capacity of the files its
// data comes from, so an absurd header fails before anything is allocated.
std::uintmax_t data_capacity(std::uintmax_t file_bytes, bool compressed = true);
// Size of a data file named by a header (relative to the header's folder):
// must exist and be a regular file (not a device or a pipe). Throws Failure.
std::uintmax_t named_data_file_size(const std::string& header_path, const std::string& name);

// --- ITK (src/io/itk_read_image.cpp, src/io/itk_write_image.cpp) -----------
// Registers the ITK ImageIO factories of the supported formats (once).
void itk_register_factories();
Result<AnyImage> itk_read_label_image(const std::string& path, const ImageReadOptions& options);
// Writes `image` as NIfTI to `file` (compressed when it ends in .gz); uint8
// when every label fits, else uint16. Throws Failure.
template <int D>
void itk_write_nifti(const LabelImage<D>& image, const std::string& file);

}  // namespace hord::io
