// The per-thread vectors of a tbb::combinable concatenated into one exact
// allocation, each thread's freed once copied (the minimal faces and edges
// of an analysis, the image's faces: hundreds of MB on aal, where growing
// the result by insertion copied it again and raised the peak). The order is
// combine_each's; callers that need a deterministic one sort afterwards.
#pragma once
#include <tbb/combinable.h>

#include <cstddef>
#include <vector>

namespace hord::util {

template <class T>
std::vector<T> concatenate(tbb::combinable<std::vector<T>>& local) {
  std::size_t n = 0;
  local.combine_each([&](const std::vector<T>& v) { n += v.size(); });
  std::vector<T> out;
  out.reserve(n);
  local.combine_each([&](std::vector<T>& v) {
    out.insert(out.end(), v.begin(), v.end());
    v = {};
  });
  return out;
}

}  // namespace hord::util
