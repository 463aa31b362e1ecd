// Writing an arbitrary buffer with ITK (any component type, components and
// 1..4 axes). The library writes labels through write_label_image; this exists
// so that tests can produce NRRD, MetaImage, PNG, TIFF, float, signed, RGB and
// 4D files to feed the reader. No ITK headers here.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "hord/error.hpp"

namespace hord::io {

enum class RawType { u8, i8, u16, i16, u32, i32, u64, i64, f32, f64 };
enum class RawPixel { scalar, rgb, rgba, vector };

struct RawImageSpec {
  RawType type = RawType::u8;
  RawPixel pixel = RawPixel::scalar;
  int components = 1;
  std::vector<std::int64_t> dims;  // 1..4 axes, axis 0 fastest
  std::vector<double> spacing;     // empty: all 1
  std::vector<double> origin;      // empty: all 0
  std::vector<double> direction;   // row-major n x n, column a = axis a; empty: identity
  bool compress = false;           // ITK's UseCompression (MetaImage, NRRD, TIFF)
};

// Writes `data` (product(dims) * components values of `type`, interleaved)
// with the ITK writer the extension of `path` selects. Not atomic.
Result<void> itk_write_raw(const std::string& path, const RawImageSpec& spec, const void* data);

}  // namespace hord::io
