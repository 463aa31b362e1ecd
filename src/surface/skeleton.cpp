#include "surface/skeleton.hpp"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>

#include "util/concatenate.hpp"

namespace hord::surface {

template <int D>
void owned_min_faces(const LinearTree<D>& t, std::size_t i, std::vector<MinFace<D>>& out) {
  const Point<D> a = t.anchor(i);
  const std::int32_t s = t.leaf_size(i);
  for (int ax = 0; ax < D; ++ax)
    for (int side = 0; side < 2; ++side) {
      Point<D> probe = a;
      probe[ax] = side ? a[ax] + s : a[ax] - 1;
      const std::int64_t n = t.find_near_or_none(probe, i);
      const std::int32_t ns = n >= 0 ? t.leaf_size(static_cast<std::size_t>(n)) : 0;
      // Owned by the smaller leaf; between equals by the leaf below; the
      // outside counts as bigger than everything.
      if (n >= 0 && ns < s) continue;
      if (n >= 0 && ns == s && side == 0) continue;
      MinFace<D> f;
      f.axis = ax;
      f.anchor = a;
      if (side) f.anchor[ax] = a[ax] + s;
      f.size = s;
      f.below = static_cast<std::int32_t>(side ? static_cast<std::int64_t>(i) : n);
      f.above = static_cast<std::int32_t>(side ? n : static_cast<std::int64_t>(i));
      out.push_back(f);
    }
}

template <int D>
std::vector<MinFace<D>> minimal_faces(const LinearTree<D>& t) {
  tbb::combinable<std::vector<MinFace<D>>> local;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, t.size(), 1024), [&](const auto& r) {
    auto& out = local.local();
    for (std::size_t i = r.begin(); i != r.end(); ++i) owned_min_faces(t, i, out);
  });
  std::vector<MinFace<D>> faces = util::concatenate(local);
  tbb::parallel_sort(faces.begin(), faces.end(), [](const MinFace<D>& x, const MinFace<D>& y) {
    if (x.axis != y.axis) return x.axis < y.axis;
    return x.anchor < y.anchor;
  });
  return faces;
}

void owned_min_edges(const LinearTree<3>& t, std::size_t i, std::vector<MinEdge>& out) {
  const Point<3> a = t.anchor(i);
  const std::int32_t s = t.leaf_size(i);
  for (int ax = 0; ax < 3; ++ax) {
    const int b = (ax + 1) % 3, c = (ax + 2) % 3;
    for (int ob = 0; ob < 2; ++ob)
      for (int oc = 0; oc < 2; ++oc) {
        Point<3> e = a;  // the edge's start corner
        e[b] += ob * s;
        e[c] += oc * s;
        MinEdge me;
        me.axis = ax;
        me.anchor = e;
        me.length = s;
        bool smaller = false, owner = true;
        const int qb[4] = {-1, 0, 0, -1}, qc[4] = {-1, -1, 0, 0};
        // The quadrant inside leaf i itself needs no search.
        const int own_b = ob ? -1 : 0, own_c = oc ? -1 : 0;
        for (int q = 0; q < 4; ++q) {
          Point<3> p = e;
          p[b] += qb[q];
          p[c] += qc[q];
          const std::int64_t n = qb[q] == own_b && qc[q] == own_c ? static_cast<std::int64_t>(i) : t.find_near_or_none(p, i);
          me.around[q] = static_cast<std::int32_t>(n);
          if (n < 0) continue;
          const std::int32_t ns = t.leaf_size(static_cast<std::size_t>(n));
          if (ns < s) smaller = true;
          if (ns > s) me.full_in_all = false;
          if (ns == s && n < static_cast<std::int64_t>(i)) owner = false;
        }
        // Split by a smaller leaf: the halves belong to the smaller leaves.
        if (smaller || !owner) continue;
        out.push_back(me);
      }
  }
}

std::vector<MinEdge> minimal_edges(const LinearTree<3>& t) {
  tbb::combinable<std::vector<MinEdge>> local;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, t.size(), 1024), [&](const auto& r) {
    auto& out = local.local();
    for (std::size_t i = r.begin(); i != r.end(); ++i) owned_min_edges(t, i, out);
  });
  std::vector<MinEdge> edges = util::concatenate(local);
  tbb::parallel_sort(edges.begin(), edges.end(), [](const MinEdge& x, const MinEdge& y) {
    if (x.axis != y.axis) return x.axis < y.axis;
    return x.anchor < y.anchor;
  });
  return edges;
}

template std::vector<MinFace<2>> minimal_faces(const LinearTree<2>&);
template std::vector<MinFace<3>> minimal_faces(const LinearTree<3>&);
template void owned_min_faces(const LinearTree<2>&, std::size_t, std::vector<MinFace<2>>&);
template void owned_min_faces(const LinearTree<3>&, std::size_t, std::vector<MinFace<3>>&);

}  // namespace hord::surface
