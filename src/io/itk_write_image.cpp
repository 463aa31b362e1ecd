// Writing images with ITK's ImageIO layer: NIfTI label images for the library
// (write_label_image) and arbitrary buffers for tests (itk_write_raw).
#include <itkImageIOBase.h>
#include <itkImageIOFactory.h>
#include <itkNiftiImageIO.h>

#include <algorithm>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "io/image_io_internal.hpp"
#include "io/itk_write_raw.hpp"

namespace hord::io {
namespace {

using IOComponent = itk::IOComponentEnum;
using IOPixel = itk::IOPixelEnum;

std::string itk_text(const itk::ExceptionObject& e) {
  const char* d = e.GetDescription();
  return condense_itk_message(d && *d ? d : e.what());
}

IOComponent to_itk(RawType t) {
  switch (t) {
    case RawType::u8: return IOComponent::UCHAR;
    case RawType::i8: return IOComponent::CHAR;
    case RawType::u16: return IOComponent::USHORT;
    case RawType::i16: return IOComponent::SHORT;
    case RawType::u32: return IOComponent::UINT;
    case RawType::i32: return IOComponent::INT;
    case RawType::u64: return IOComponent::ULONGLONG;
    case RawType::i64: return IOComponent::LONGLONG;
    case RawType::f32: return IOComponent::FLOAT;
    case RawType::f64: return IOComponent::DOUBLE;
  }
  return IOComponent::UNKNOWNCOMPONENTTYPE;
}

IOPixel to_itk(RawPixel p) {
  switch (p) {
    case RawPixel::scalar: return IOPixel::SCALAR;
    case RawPixel::rgb: return IOPixel::RGB;
    case RawPixel::rgba: return IOPixel::RGBA;
    case RawPixel::vector: return IOPixel::VECTOR;
  }
  return IOPixel::UNKNOWNPIXELTYPE;
}

// Sets up `io` from `spec` and writes `data` to `file`. Throws Failure.
void write_with(itk::ImageIOBase& io, const std::string& file, const RawImageSpec& spec, const void* data) {
  const auto n = static_cast<unsigned>(spec.dims.size());
  if (n < 1 || n > 4) throw Failure("can only write images of 1 to 4 axes");
  io.SetNumberOfDimensions(n);
  itk::ImageIORegion region(n);
  for (unsigned a = 0; a < n; ++a) {
    if (spec.dims[a] <= 0) throw Failure("image sizes must be at least 1");
    io.SetDimensions(a, static_cast<itk::SizeValueType>(spec.dims[a]));
    io.SetSpacing(a, spec.spacing.empty() ? 1.0 : spec.spacing.at(a));
    io.SetOrigin(a, spec.origin.empty() ? 0.0 : spec.origin.at(a));
    std::vector<double> col(n, 0.0);
    for (unsigned r = 0; r < n; ++r)
      col[r] = spec.direction.empty() ? (r == a ? 1.0 : 0.0) : spec.direction.at(r * n + a);
    io.SetDirection(a, col);
    region.SetIndex(a, 0);
    region.SetSize(a, static_cast<itk::SizeValueType>(spec.dims[a]));
  }
  io.SetIORegion(region);
  io.SetPixelType(to_itk(spec.pixel));
  io.SetComponentType(to_itk(spec.type));
  io.SetNumberOfComponents(static_cast<unsigned>(spec.components));
  io.SetUseCompression(spec.compress);
  io.SetFileName(file);
  try {
    io.WriteImageInformation();
    io.Write(data);
  } catch (const itk::ExceptionObject& e) {
    throw Failure("cannot write image: " + itk_text(e));
  }
}

}  // namespace

Result<void> itk_write_raw(const std::string& path, const RawImageSpec& spec, const void* data) {
  return catch_failure(path, [&] {
    itk_register_factories();
    itk::ImageIOBase::Pointer io = itk::ImageIOFactory::CreateImageIO(path.c_str(), itk::IOFileModeEnum::WriteMode);
    if (!io) throw Failure("no ITK writer for this file extension");
    write_with(*io, path, spec, data);
  });
}

template <int D>
void itk_write_nifti(const LabelImage<D>& image, const std::string& file) {
  const bool small = std::all_of(image.labels.begin(), image.labels.end(), [](Label l) { return l <= 255; });
  RawImageSpec spec;
  spec.type = small ? RawType::u8 : RawType::u16;
  spec.dims.assign(image.dims.begin(), image.dims.end());
  spec.spacing.assign(image.frame.spacing.begin(), image.frame.spacing.end());
  spec.origin.assign(image.frame.origin.begin(), image.frame.origin.end());
  spec.direction.assign(image.frame.direction.begin(), image.frame.direction.end());
  // NiftiImageIO compresses by the file name (.nii.gz), which is why the
  // temporary file keeps the suffix. ITK writes LPS geometry as RAS.
  auto io = itk::NiftiImageIO::New();
  if (small) {
    std::vector<std::uint8_t> bytes(image.labels.size());
    std::transform(image.labels.begin(), image.labels.end(), bytes.begin(),
                   [](Label l) { return static_cast<std::uint8_t>(l); });
    write_with(*io, file, spec, bytes.data());
  } else {
    write_with(*io, file, spec, image.labels.data());
  }
}

template void itk_write_nifti<2>(const LabelImage<2>&, const std::string&);
template void itk_write_nifti<3>(const LabelImage<3>&, const std::string&);

}  // namespace hord::io
