// Reading label images through ITK's ImageIO layer (NIfTI, NRRD, MetaImage,
// PNG, TIFF). We use ImageIOBase directly rather than itk::ImageFileReader so
// the header can be inspected, and sizes checked, before any voxel buffer is
// allocated, and so that any component type can be converted with our checks.
//
// Geometry is ITK's: origin, spacing and direction exactly as ImageIOBase
// reports them. In particular ITK's NIfTI reader converts the file's RAS
// coordinates to LPS (x and y negated). We keep that convention on purpose:
// 3D Slicer and ParaView read images the ITK way, and our meshes must overlay
// the image there.
#include <itkImageIOBase.h>
#include <itkImageIOFactory.h>
#include <itkMetaImageIO.h>
#include <itkMetaImageIOFactory.h>
#include <itkNiftiImageIOFactory.h>
#include <itkNrrdImageIOFactory.h>
#include <itkPNGImageIOFactory.h>
#include <itkTIFFImageIOFactory.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <new>
#include <string>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "io/image_io_internal.hpp"

namespace hord::io {
namespace {

using IOComponent = itk::IOComponentEnum;
using IOPixel = itk::IOPixelEnum;

std::string itk_text(const itk::ExceptionObject& e) {
  const char* d = e.GetDescription();
  return condense_itk_message(d && *d ? d : e.what());
}

const char* format_of_extension(const std::string& ext) {
  if (ext == ".nii" || ext == ".nii.gz") return "NIfTI";
  if (ext == ".nrrd" || ext == ".nhdr") return "NRRD";
  if (ext == ".mha" || ext == ".mhd") return "MetaImage";
  if (ext == ".png") return "PNG";
  if (ext == ".tif" || ext == ".tiff") return "TIFF";
  return nullptr;
}

std::size_t component_size(IOComponent t) {
  switch (t) {
    case IOComponent::UCHAR: return sizeof(unsigned char);
    case IOComponent::CHAR: return sizeof(signed char);
    case IOComponent::USHORT: return sizeof(unsigned short);
    case IOComponent::SHORT: return sizeof(short);
    case IOComponent::UINT: return sizeof(unsigned int);
    case IOComponent::INT: return sizeof(int);
    case IOComponent::ULONG: return sizeof(unsigned long);
    case IOComponent::LONG: return sizeof(long);
    case IOComponent::ULONGLONG: return sizeof(unsigned long long);
    case IOComponent::LONGLONG: return sizeof(long long);
    case IOComponent::FLOAT: return sizeof(float);
    case IOComponent::DOUBLE: return sizeof(double);
    default: return 0;
  }
}

// Voxel values as read, before conversion. Calls f(static_cast<const T*>(p))
// with the C++ type of the ITK component type.
template <class F>
void with_component_type(IOComponent t, const void* p, F&& f) {
  switch (t) {
    case IOComponent::UCHAR: return f(static_cast<const unsigned char*>(p));
    case IOComponent::CHAR: return f(static_cast<const signed char*>(p));
    case IOComponent::USHORT: return f(static_cast<const unsigned short*>(p));
    case IOComponent::SHORT: return f(static_cast<const short*>(p));
    case IOComponent::UINT: return f(static_cast<const unsigned int*>(p));
    case IOComponent::INT: return f(static_cast<const int*>(p));
    case IOComponent::ULONG: return f(static_cast<const unsigned long*>(p));
    case IOComponent::LONG: return f(static_cast<const long*>(p));
    case IOComponent::ULONGLONG: return f(static_cast<const unsigned long long*>(p));
    case IOComponent::LONGLONG: return f(static_cast<const long long*>(p));
    case IOComponent::FLOAT: return f(static_cast<const float*>(p));
    case IOComponent::DOUBLE: return f(static_cast<const double*>(p));
    default: throw Failure("unsupported voxel type");
  }
}

// Allocation with enough alignment for any component type. Not initialised:
// if a header lies about the size, the read fails without having touched
// (and so committed) the whole buffer.
struct RawBuffer {
  std::unique_ptr<std::max_align_t[]> storage;
  explicit RawBuffer(std::size_t bytes)
      : storage(new std::max_align_t[(bytes + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t)]) {}
  void* data() { return storage.get(); }
};

template <int D>
Frame<D> read_frame(itk::ImageIOBase& io) {
  Frame<D> f;
  for (int a = 0; a < D; ++a) {
    const auto ua = static_cast<unsigned>(a);
    f.spacing[a] = io.GetSpacing(ua);
    f.origin[a] = io.GetOrigin(ua);
    const std::vector<double> col = io.GetDirection(ua);  // world direction of index axis a
    for (int r = 0; r < D; ++r)
      f.direction[r * D + a] = static_cast<std::size_t>(r) < col.size() ? col[static_cast<std::size_t>(r)] : 0.0;
  }
  for (int a = 0; a < D; ++a) {
    if (!(std::isfinite(f.spacing[a]) && f.spacing[a] > 0))
      throw Failure(fmt::format("invalid voxel spacing {} along axis {} (must be finite and > 0)",
                                value_text(f.spacing[a]), a));
    if (!std::isfinite(f.origin[a]))
      throw Failure(fmt::format("invalid origin {} along axis {}", value_text(f.origin[a]), a));
  }
  for (double v : f.direction)
    if (!std::isfinite(v)) throw Failure("direction matrix has non-finite entries");
  // ITK's RAS -> LPS flip turns zeros into -0; keep printed frames tidy.
  for (double& v : f.direction) v = v == 0 ? 0.0 : v;
  for (double& v : f.origin) v = v == 0 ? 0.0 : v;
  double det = 0;
  if constexpr (D == 2) {
    det = f.direction[0] * f.direction[3] - f.direction[1] * f.direction[2];
  } else {
    const auto& m = f.direction;
    det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
          m[2] * (m[3] * m[7] - m[4] * m[6]);
  }
  if (!(std::abs(det) > 1e-6)) throw Failure("direction matrix is singular");
  return f;
}

// The image without its labels: sizes and frame (validated).
template <int D>
LabelImage<D> make_image(itk::ImageIOBase& io, const std::vector<std::int64_t>& dims) {
  LabelImage<D> im;
  for (int a = 0; a < D; ++a) im.dims[a] = dims[static_cast<std::size_t>(a)];
  im.frame = read_frame<D>(io);
  return im;
}

AnyImage read_with_itk(const std::string& path, const ImageReadOptions& options) {
  itk_register_factories();
  const std::string ext = image_extension(path);
  if (ext == ".nii" || ext == ".nii.gz") nifti_precheck(path, ext == ".nii.gz", options.max_voxels);
  // Where the voxel data comes from, and how much it can hold at most.
  std::optional<std::uintmax_t> detached;
  if (ext == ".mha" || ext == ".mhd") detached = metaimage_precheck(path, options.max_voxels);
  // By content: ITK's NRRD reader takes any file that starts like one.
  if (auto d = nrrd_precheck(path, options.max_voxels)) detached = d;
  if (ext == ".hdr") {  // Analyze / NIfTI pair: the voxels are in the .img
    const std::string stem = path.substr(0, path.size() - 4);
    std::error_code ec;
    const bool gz = !std::filesystem::exists(stem + ".img", ec) && std::filesystem::exists(stem + ".img.gz", ec);
    const std::string img = stem + (gz ? ".img.gz" : ".img");
    detached = std::filesystem::is_regular_file(img, ec) ? data_capacity(std::filesystem::file_size(img, ec), gz)
                                                         : data_capacity(0, false);
  }
  // By content, whatever the name: ITK's TIFF and PNG readers go by it too.
  tiff_precheck(path);
  png_precheck(path);
  itk::ImageIOBase::Pointer io;
  try {
    io = itk::ImageIOFactory::CreateImageIO(path.c_str(), itk::IOFileModeEnum::ReadMode);
  } catch (const itk::ExceptionObject& e) {
    throw Failure("cannot read image: " + itk_text(e));
  }
  if (!io && (ext == ".mha" || ext == ".mhd") && path.compare(path.size() - ext.size(), ext.size(), ext) != 0) {
    // MetaImageIO recognises only lower-case extensions; the format itself
    // does not care, so ".MHA" is read by asking it directly.
    io = itk::MetaImageIO::New();
  }
  if (!io) {
    if (const char* fmt_name = format_of_extension(ext))
      throw Failure(fmt::format("not a valid {} file (unrecognised or corrupt header)", fmt_name));
    throw Failure(fmt::format("unknown image format{}; supported: {}",
                              ext.empty() ? std::string(" (no file extension)") : " '" + ext + "'",
                              kSupportedReadFormats));
  }

  io->SetFileName(path);
  // An indexed (palette) PNG or TIFF label image stores the label as the index:
  // read the indices, not the colours they map to.
  io->SetExpandRGBPalette(false);
  try {
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    throw Failure("cannot read image header: " + itk_text(e));
  }

  // --- sizes, checked before anything is allocated ------------------------
  const unsigned file_ndim = io->GetNumberOfDimensions();
  std::vector<std::int64_t> dims;
  for (unsigned a = 0; a < file_ndim; ++a) {
    const auto d = io->GetDimensions(a);
    if (d > static_cast<itk::SizeValueType>(std::numeric_limits<std::int64_t>::max()))
      throw Failure(fmt::format("image size along axis {} is absurd ({})", a, d));
    dims.push_back(static_cast<std::int64_t>(d));
  }
  if (dims.empty()) throw Failure("image has no axes");
  const std::int64_t voxels = checked_voxel_count(dims, options.max_voxels);
  // Only the first three axes are spatial; trailing axes of size 1 (e.g. a
  // NIfTI with t = 1) carry no data and are dropped.
  std::vector<std::int64_t> kept = dims;
  while (kept.size() > 3 && kept.back() == 1) kept.pop_back();
  if (kept.size() > 3)
    throw Failure(fmt::format("image is {}D ({}); only 2D and 3D label images are supported", kept.size(),
                              dims_string(dims)));
  if (kept.size() < 2) throw Failure(fmt::format("image is 1D ({}); only 2D and 3D label images are supported",
                                                 dims_string(dims)));

  const unsigned ncomp = io->GetNumberOfComponents();
  const IOPixel pixel = io->GetPixelType();
  // An RGB(A) image whose colour channels are equal (and alpha opaque) is a
  // grey image saved by a paint program; we accept it as labels. Anything
  // else with several components is not a label image.
  const bool grey_candidate = (pixel == IOPixel::RGB && ncomp == 3) || (pixel == IOPixel::RGBA && ncomp == 4);
  if (ncomp == 0) throw Failure("image has 0 components per voxel");
  if (ncomp > 1 && !grey_candidate)
    throw Failure(fmt::format("image has {} components per voxel (RGB/vector images are not label images)", ncomp));

  const IOComponent ctype = io->GetComponentType();
  const std::size_t csize = component_size(ctype);
  if (csize == 0)
    throw Failure(fmt::format("unsupported voxel type '{}'",
                              itk::ImageIOBase::GetComponentTypeAsString(ctype)));
  const auto nvox = static_cast<std::size_t>(voxels);
  if (nvox > std::numeric_limits<std::size_t>::max() / ncomp / csize)
    throw Failure(fmt::format("image of {} voxels is too large for memory", dims_string(dims)));
  const std::size_t bytes = nvox * ncomp * csize;
  {
    std::error_code ec;
    const auto fsize = std::filesystem::file_size(path, ec);
    const std::uintmax_t capacity = detached ? *detached : data_capacity(ec ? 0 : fsize);
    if (bytes > capacity)
      throw Failure(fmt::format("file is truncated or corrupt: {} voxels need {} bytes of data, more than the {} can "
                                "hold even compressed",
                                dims_string(dims), bytes, detached ? "data file" : fmt::format("{}-byte file", fsize)));
  }

  // The frame is checked before the (possibly long) read.
  AnyImage out = kept.size() == 2 ? AnyImage(make_image<2>(*io, kept)) : AnyImage(make_image<3>(*io, kept));

  itk::ImageIORegion region(file_ndim);
  for (unsigned a = 0; a < file_ndim; ++a) {
    region.SetIndex(a, 0);
    region.SetSize(a, io->GetDimensions(a));
  }
  io->SetIORegion(region);

  std::vector<Label> labels;
  const bool direct = ncomp == 1 && ctype == IOComponent::USHORT;
  try {
    if (direct) {
      // uint16 is our label type: read in place, no second buffer.
      labels.resize(nvox);
      io->Read(labels.data());
    } else {
      RawBuffer raw(bytes);
      io->Read(raw.data());
      labels.resize(nvox);
      with_component_type(ctype, raw.data(), [&](const auto* values) {
        if (ncomp == 1) {
          convert_to_labels(values, nvox, labels.data(), 0, kept);
          return;
        }
        using T = std::remove_cv_t<std::remove_pointer_t<decltype(values)>>;
        // Opaque alpha: the maximum of an integer type, 1 for floats.
        const T opaque = std::is_floating_point_v<T> ? T(1) : std::numeric_limits<T>::max();
        std::vector<T> grey(nvox);
        for (std::size_t i = 0; i < nvox; ++i) {
          const T* p = values + i * ncomp;
          if (p[1] != p[0] || p[2] != p[0] || (ncomp == 4 && p[3] != opaque))
            throw Failure(fmt::format(
                "image has {} components per voxel and pixel {} is not grey (RGB/vector images are not "
                "label images; only RGB{} with equal channels{} is accepted, as grey)",
                ncomp, index_text(static_cast<std::int64_t>(i), kept), ncomp == 4 ? "A" : "",
                ncomp == 4 ? " and opaque alpha" : ""));
          grey[i] = p[0];
        }
        convert_to_labels(grey.data(), nvox, labels.data(), 0, kept);
      });
    }
  } catch (const itk::ExceptionObject& e) {
    throw Failure("cannot read voxel data (truncated or corrupt file?): " + itk_text(e));
  }

  std::visit([&](auto& im) { im.labels = std::move(labels); }, out);
  return out;
}

}  // namespace

// Explicit registration of exactly the formats we support: does not depend on
// static initialisation inside a static library, and keeps other ITK formats
// (which we do not test) out.
void itk_register_factories() {
  static std::once_flag once;
  std::call_once(once, [] {
    itk::NiftiImageIOFactory::RegisterOneFactory();
    itk::NrrdImageIOFactory::RegisterOneFactory();
    itk::MetaImageIOFactory::RegisterOneFactory();
    itk::PNGImageIOFactory::RegisterOneFactory();
    itk::TIFFImageIOFactory::RegisterOneFactory();
  });
}

Result<AnyImage> itk_read_label_image(const std::string& path, const ImageReadOptions& options) {
  try {
    return catch_failure(path, [&] { return read_with_itk(path, options); });
  } catch (const itk::ExceptionObject& e) {  // not a std::exception in every ITK build
    return Error{path + ": " + itk_text(e)};
  } catch (...) {
    return Error{path + ": unexpected error while reading the image"};
  }
}

}  // namespace hord::io
