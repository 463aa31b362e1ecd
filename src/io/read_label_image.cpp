// Entry points for reading label images: checks that the file can be opened,
// then dispatches by extension (INR to our reader, everything else to ITK).
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <tuple>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "hord/image_io.hpp"
#include "io/image_io_internal.hpp"

namespace hord {

namespace {

// Where a frame puts the corner voxel centres, against an affine's frame; 2D
// images compare their two world axes with the first two of the affine's.
double distance_to(const Frame<3>& f, const Frame<3>& g, const std::array<std::int64_t, 3>& dims) {
  return corner_distance(f, g, dims);
}
double distance_to(const Frame<2>& f, const Frame<3>& g, const std::array<std::int64_t, 3>& dims) {
  double worst = 0;
  for (int corner = 0; corner < 4; ++corner) {
    const Vec<2> i{(corner & 1) ? static_cast<double>(dims[0] - 1) : 0.0, (corner & 2) ? static_cast<double>(dims[1] - 1) : 0.0};
    const auto p = f.to_world(i);
    const auto q = g.to_world({i[0], i[1], 0.0});
    worst = std::max(worst, std::hypot(p[0] - q[0], p[1] - q[1]));
  }
  return worst;
}

void set_frame(Frame<3>& f, const Frame<3>& g) { f = g; }
void set_frame(Frame<2>& f, const Frame<3>& g) {
  f.origin = {g.origin[0], g.origin[1]};
  f.spacing = {g.spacing[0], g.spacing[1]};
  f.direction = {g.direction[0], g.direction[1], g.direction[3], g.direction[4]};
}

// Says which header transform ITK's frame is, applies the caller's choice and
// writes the warning about disagreeing transforms.
Result<void> resolve_nifti_frame(const std::string& path, AnyImage& image, const NiftiTransforms& t,
                                 NiftiFrame choice, ImageReadInfo& info) {
  const auto tol = [](const auto& im) { return 1e-3 * im.frame.min_spacing(); };
  std::string itk_source;
  std::visit(
      [&](auto& im) {
        for (const auto& [name, code, affine] : {std::tuple{"sform", t.sform_code, t.sform}, std::tuple{"qform", t.qform_code, t.qform}}) {
          if (code <= 0 || !itk_source.empty()) continue;
          auto g = frame_of_nifti_affine(affine);
          if (g && distance_to(im.frame, *g, t.dims) <= tol(im)) itk_source = name;
        }
      },
      image);
  if (choice == NiftiFrame::Itk) {
    info.frame_source = itk_source;
    if (t.disagree())
      info.warning = fmt::format(
          "{}: the NIfTI qform and sform disagree: they put the corner voxels up to {:.1f} mm apart; using {} (ITK's "
          "rule; FSL and nibabel use the sform)",
          path, t.corner_distance_mm(),
          itk_source.empty() ? std::string("ITK's frame, which matches neither exactly") : "the " + itk_source);
    return {};
  }
  const bool q = choice == NiftiFrame::Qform;
  const char* name = q ? "qform" : "sform";
  if ((q ? t.qform_code : t.sform_code) <= 0)
    return Error{fmt::format("{}: --nifti-frame {}: the file has no {} ({}_code is 0)", path, name, name, name)};
  auto g = frame_of_nifti_affine(q ? t.qform : t.sform);
  if (!g) return Error{fmt::format("{}: --nifti-frame {}: {}", path, name, g.error())};
  std::visit([&](auto& im) { set_frame(im.frame, *g); }, image);
  info.frame_source = name;
  return {};
}

}  // namespace

Result<NiftiFrame> parse_nifti_frame(const std::string& name) {
  if (name == "qform") return NiftiFrame::Qform;
  if (name == "sform") return NiftiFrame::Sform;
  return Error{fmt::format("--nifti-frame {}: expected qform or sform", name)};
}

Result<AnyImage> read_label_image(const std::string& path, const ImageReadOptions& options, ImageReadInfo* info) {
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
  ImageReadInfo local;
  ImageReadInfo& in = info ? *info : local;
  in = {};
  const bool nifti = ext == ".nii" || ext == ".nii.gz";
  if (nifti) {
    auto t = read_nifti_transforms(path);
    if (!t) return Error{t.error()};
    in.nifti = *t;
  }
  if (in.nifti) {
    auto done = resolve_nifti_frame(path, r.value(), *in.nifti, options.nifti_frame, in);
    if (!done) return Error{done.error()};
  } else if (options.nifti_frame != NiftiFrame::Itk) {
    return Error{path + ": --nifti-frame applies to NIfTI-1 files only"};
  }
  return r;
}

Result<Image3> read_label_image_3d(const std::string& path, const ImageReadOptions& options) {
  Result<AnyImage> r = read_label_image(path, options, nullptr);
  if (!r) return Error{r.error()};
  if (auto* im3 = std::get_if<Image3>(&r.value())) return std::move(*im3);
  const auto& im2 = std::get<Image2>(r.value());
  return Error{path + ": is a 2D image (" + std::to_string(im2.dims[0]) + " x " + std::to_string(im2.dims[1]) +
               "); a 3D label image is required"};
}

}  // namespace hord
