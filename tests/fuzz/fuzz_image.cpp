// The ITK readers behind read_label_image, with our pre-checks in front
// (src/io/prechecks.cpp, src/io/itk_read_image.cpp): NIfTI (.nii, .nii.gz),
// NRRD (.nrrd, .nhdr), MetaImage (.mha, .mhd), PNG, TIFF. The first byte
// picks the file name extension, the rest is the file.
#include <itkObject.h>

#include "image_checks.hpp"

namespace {
constexpr const char* kNames[] = {"input.nii", "input.nii.gz", "input.nrrd", "input.nhdr",
                                  "input.mha", "input.mhd",    "input.png",  "input.tif"};
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  itk::Object::GlobalWarningDisplayOff();  // ITK warnings on stderr only slow the fuzzer down
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hord::fuzz;
  if (size < 1) return 0;
  const char* name = kNames[data[0] % std::size(kNames)];
  const std::string path = write_scratch(name, data + 1, size - 1);
  const auto r = hord::read_label_image(path);
  if (!r) {
    require_error_names_file(r.error(), path);
    return 0;
  }
  require_sane_image(r.value());
  return 0;
}
