// Property fuzzing of the 2D mesher: a small label image (up to 24^2 pixels,
// up to 6 labels, random spacing and direction) and a θ and H picked by the
// bytes (see mesher_input.hpp); make_mesh must not crash and hord check (run
// in process by make_mesh) must pass.
#include <tbb/global_control.h>

#include "mesher_input.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  static tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hord::fuzz::require_mesh_guarantees(hord::fuzz::decode_mesher_case<2>(data, size, 24));
  return 0;
}
