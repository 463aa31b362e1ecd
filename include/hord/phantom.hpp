// Built-in synthetic label images: the bundled default inputs and test data.
#pragma once
#include <string>
#include <vector>

#include "hord/error.hpp"
#include "hord/image_io.hpp"

namespace hord {

struct PhantomInfo {
  std::string name;
  int dim;            // 2 or 3
  int default_size;   // voxels along the longest axis
  std::string description;
};

// Every phantom, in a stable order.
const std::vector<PhantomInfo>& phantom_catalogue();

// Builds phantom `name` with `size` voxels along its longest axis (0: the
// default). Unit isotropic spacing, origin 0, identity direction. Deterministic.
Result<AnyImage> make_phantom(const std::string& name, int size = 0);

}  // namespace hord
