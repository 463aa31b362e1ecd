#include <array>
#include <vector>

#include "hord/image.hpp"

namespace hord {

template <int D>
std::vector<LabelCount> count_labels(const LabelImage<D>& image) {
  std::vector<std::int64_t> counts(kMaxLabel + 1, 0);
  for (Label l : image.labels) ++counts[l];
  std::vector<LabelCount> out;
  for (int l = 0; l <= kMaxLabel; ++l)
    if (counts[l] > 0) out.push_back({static_cast<Label>(l), counts[l]});
  return out;
}

template std::vector<LabelCount> count_labels(const LabelImage<2>&);
template std::vector<LabelCount> count_labels(const LabelImage<3>&);

}  // namespace hord
