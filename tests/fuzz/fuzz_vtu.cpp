// VTK XML unstructured grid reader (src/io/vtu_read.cpp): tag scanner, ascii, inline base64,
// appended raw and base64 data, zlib blocks, UInt32/UInt64 headers, both byte orders.
// The first byte sets the read options (label array, allow_2d).
#include "mesh_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hord::fuzz::read_mesh_input(data, size, hord::MeshFormat::Vtu, "input.vtu");
  return 0;
}
