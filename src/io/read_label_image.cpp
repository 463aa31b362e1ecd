// Entry points for reading label images: checks that the file can be opened,
// then dispatches by extension (INR to our reader, everything else to ITK).
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "hord/image_io.hpp"
#include "io/image_io_internal.hpp"

namespace hord {

Result<AnyImage> read_label_image(const std::string& path, const ImageReadOptions& options) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st)) return Error{path + ": no such file"};
  if (std::filesystem::is_directory(st)) return Error{path + ": is a directory, not an image file"};
  // Say "permission denied" rather than letting the readers guess at a format.
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    std::fclose(f);
  } else {
    return Error{path + ": cannot open: " + std::strerror(errno)};
  }

  const std::string ext = io::image_extension(path);
  Result<AnyImage> r = [&]() -> Result<AnyImage> {
    if (ext == ".inr" || ext == ".inr.gz") {
      Result<Image3> im = io::read_inr(path, options);
      if (!im) return Error{im.error()};
      return AnyImage(std::move(im).value());
    }
    return io::itk_read_label_image(path, options);
  }();
  if (!r) return Error{io::one_line(r.error())};
  return r;
}

Result<Image3> read_label_image_3d(const std::string& path, const ImageReadOptions& options) {
  Result<AnyImage> r = read_label_image(path, options);
  if (!r) return Error{r.error()};
  if (auto* im3 = std::get_if<Image3>(&r.value())) return std::move(*im3);
  const auto& im2 = std::get<Image2>(r.value());
  return Error{path + ": is a 2D image (" + std::to_string(im2.dims[0]) + " x " + std::to_string(im2.dims[1]) +
               "); a 3D label image is required"};
}

}  // namespace hord
