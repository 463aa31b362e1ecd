// Which labels a leaf holds: up to two exactly, or "three or more". Kept as a
// pyramid of summaries over aligned blocks (levels >= 2; smaller blocks are
// read from the image directly), built once, so a leaf is answered in O(1).
#pragma once
#include <cstdint>
#include <vector>

#include "octree/rooted_grid.hpp"

namespace hord::octree {

struct LabelSet {
  Label a = 0, b = 0;   // a <= b; a == b when one label
  std::uint8_t n = 0;   // 0 (empty), 1, 2, or 3 meaning three or more
  void add(Label l) {
    if (n == 0) {
      a = b = l, n = 1;
    } else if (n == 1) {
      if (l != a) a = std::min(a, l), b = std::max(b, l), n = 2;  // a was == b
    } else if (n == 2) {
      if (l != a && l != b) n = 3;
    }
  }
  void merge(const LabelSet& o) {
    if (o.n == 3 || n == 3) {
      n = 3;
      return;
    }
    if (o.n >= 1) add(o.a);
    if (o.n == 2) add(o.b);
  }
  bool has(Label l) const { return n >= 1 && (l == a || l == b); }
};

template <int D>
class LabelPyramid {
 public:
  LabelPyramid(const RootedGrid<D>& grid, int root_level);
  // Labels inside the cube of 2^level voxels at `anchor`.
  LabelSet query(const Point<D>& anchor, int level) const;

 private:
  static constexpr int kBase = 2;  // lowest stored level
  const RootedGrid<D>* grid_;
  int root_level_;
  std::vector<std::vector<LabelSet>> levels_;  // levels_[k - kBase], dense, Morton-indexed
};

}  // namespace hord::octree
