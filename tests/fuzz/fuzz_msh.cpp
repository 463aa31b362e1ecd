// Gmsh reader (src/io/msh_read.cpp): MSH 2.2 and 4.1, ASCII and binary, physical names,
// entities, sparse node tags.
// The first byte sets the read options (label array, allow_2d).
#include "mesh_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hord::fuzz::read_mesh_input(data, size, hord::MeshFormat::Msh, "input.msh");
  return 0;
}
