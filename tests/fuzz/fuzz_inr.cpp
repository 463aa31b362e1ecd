// CGAL INR reader (src/io/inr.cpp) through read_label_image: header scan,
// sizes checked against the file, plain and gzip data, every voxel type.
#include "image_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hord::fuzz;
  const std::string path = write_scratch("input.inr", data, size);
  const auto r = hord::read_label_image(path);
  if (!r) {
    require_error_names_file(r.error(), path);
    return 0;
  }
  require_sane_image(r.value());
  return 0;
}
