// Helpers shared by the image readers and writers (see image_io_internal.hpp).
#include <cctype>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "io/image_io_internal.hpp"

namespace hord::io {

const char* const kSupportedReadFormats =
    "NIfTI (.nii, .nii.gz), NRRD (.nrrd, .nhdr), MetaImage (.mha, .mhd), PNG (.png), TIFF (.tif, .tiff), "
    "INR (.inr, .inr.gz)";

std::string one_line(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    const bool blank = c == '\n' || c == '\r' || c == '\t' || c == ' ' || c == '\v' || c == '\f';
    if (blank) {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += c;
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

std::string condense_itk_message(const std::string& description) {
  std::string s = one_line(description);
  // "itk::ERROR: NrrdImageIO(0x55d0c3a0): " says nothing to a user.
  for (const char* prefix : {"itk::ERROR: ", "ITK ERROR: "})
    if (s.rfind(prefix, 0) == 0) s.erase(0, std::strlen(prefix));
  const auto paren = s.find("(0x");
  const auto close = s.find("): ");
  if (paren != std::string::npos && close != std::string::npos && paren < close &&
      s.find(' ') > paren)  // the class name is the first word
    s.erase(0, close + 3);
  // NRRD's "[nrrd] f: trouble [nrrd] g: trouble ..." chain: the last link is the cause.
  const auto last = s.rfind("[nrrd] ");
  if (last != std::string::npos) {
    std::string cause = s.substr(last + 7);
    const auto colon = cause.find(": ");
    if (colon != std::string::npos && cause.find(' ') > colon) cause.erase(0, colon + 2);  // drop "_nrrdFoo: "
    s = "NRRD: " + cause;
  }
  return s;
}

std::string image_extension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  auto dot = name.find_last_of('.');
  if (dot == std::string::npos || dot == 0) return {};
  if (name.substr(dot) == ".gz" && dot > 0) {
    const auto dot2 = name.find_last_of('.', dot - 1);
    if (dot2 != std::string::npos && dot2 != 0) return name.substr(dot2);
  }
  return name.substr(dot);
}

std::string dims_string(const std::vector<std::int64_t>& dims) {
  std::string s;
  for (std::size_t a = 0; a < dims.size(); ++a) s += (a ? " x " : "") + std::to_string(dims[a]);
  return s;
}

std::int64_t checked_voxel_count(const std::vector<std::int64_t>& dims, std::int64_t max_voxels) {
  static const char* const kAxis[] = {"x", "y", "z", "t"};
  for (std::size_t a = 0; a < dims.size(); ++a)
    if (dims[a] <= 0)
      throw Failure(fmt::format("image has size {} along axis {} ({}); every size must be at least 1", dims[a],
                                a < 4 ? kAxis[a] : std::to_string(a).c_str(), dims_string(dims)));
  std::int64_t n = 1;
  for (std::int64_t d : dims) {
    if (n > max_voxels / d)
      throw Failure(fmt::format("image of {} voxels exceeds the limit of {} voxels (absurd header?)",
                                dims_string(dims), max_voxels));
    n *= d;
  }
  return n;
}

std::string index_text(std::int64_t linear, const std::vector<std::int64_t>& dims) {
  std::string s = "(";
  for (std::size_t a = 0; a < dims.size(); ++a) {
    if (a) s += ", ";
    s += std::to_string(linear % dims[a]);
    linear /= dims[a];
  }
  return s + ")";
}

void throw_bad_label(std::int64_t linear, const std::vector<std::int64_t>& dims, const std::string& text,
                     bool is_float) {
  if (is_float)
    throw Failure(fmt::format("voxel {} has value {}, not a label (float images are accepted only when "
                              "every value is an integer in 0..{})",
                              index_text(linear, dims), text, kMaxLabel));
  throw Failure(fmt::format("voxel {} has value {}; labels must lie in 0..{}", index_text(linear, dims), text,
                            kMaxLabel));
}

std::string value_text(double v) { return fmt::format("{}", v); }
std::string value_text(long long v) { return std::to_string(v); }
std::string value_text(unsigned long long v) { return std::to_string(v); }

}  // namespace hord::io
