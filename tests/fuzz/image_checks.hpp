// Properties every successfully read label image must have.
#pragma once
#include <cmath>
#include <variant>

#include "fuzz_common.hpp"
#include "hord/image_io.hpp"

namespace hord::fuzz {

template <int D>
void require_sane_image(const LabelImage<D>& im) {
  std::int64_t n = 1;
  for (int a = 0; a < D; ++a) {
    require(im.dims[a] >= 1, "image size below 1");
    n *= im.dims[a];
    require(std::isfinite(im.frame.spacing[a]) && im.frame.spacing[a] > 0, "bad spacing");
    require(std::isfinite(im.frame.origin[a]), "non-finite origin");
  }
  for (double v : im.frame.direction) require(std::isfinite(v), "non-finite direction");
  require(static_cast<std::int64_t>(im.labels.size()) == n, "label count differs from the sizes");
}

inline void require_sane_image(const AnyImage& im) {
  std::visit([](const auto& i) { require_sane_image(i); }, im);
}

}  // namespace hord::fuzz
