// Medit .mesh reader (src/io/medit.cpp).
// The first byte sets the read options (label array, allow_2d).
#include "mesh_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hord::fuzz::read_mesh_input(data, size, hord::MeshFormat::Medit, "input.mesh");
  return 0;
}
