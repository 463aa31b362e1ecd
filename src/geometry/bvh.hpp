// A bounding-volume hierarchy over primitives given by their boxes, in flat
// arrays, for nearest-primitive and box-overlap queries. Built by recursive
// median splits on the longest axis; deterministic.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

#include "geometry/distance.hpp"

namespace hord::geom {

template <int D>
struct Bvh {
  struct Node {
    P<D> lo, hi;
    std::int32_t left = -1, right = -1;  // children (internal nodes)
    std::int32_t begin = 0, end = 0;     // primitive range in `order` (leaves)
  };
  std::vector<Node> nodes;
  std::vector<std::int32_t> order;  // primitive ids, leaves reference ranges of it

  static constexpr int kLeafSize = 4;

  void build(const std::vector<P<D>>& lo, const std::vector<P<D>>& hi) {
    const auto n = static_cast<std::int32_t>(lo.size());
    order.resize(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    nodes.clear();
    if (n == 0) return;
    nodes.reserve(static_cast<std::size_t>(2 * n / kLeafSize + 2));
    std::vector<P<D>> cen(lo.size());
    for (std::size_t i = 0; i < lo.size(); ++i)
      for (int a = 0; a < D; ++a) cen[i][a] = 0.5 * (lo[i][a] + hi[i][a]);
    build_node(0, n, lo, hi, cen);
  }

  // Calls visit(i) -> squared distance for primitives that may be nearer than
  // the current best; returns the best (squared distance, id), id -1 if empty.
  template <class F>
  std::pair<double, std::int32_t> nearest(const P<D>& q, F&& dist2_to, double best = std::numeric_limits<double>::infinity()) const {
    std::int32_t best_id = -1;
    if (nodes.empty()) return {best, best_id};
    std::int32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top) {
      const Node& nd = nodes[static_cast<std::size_t>(stack[--top])];
      if (point_aabb_dist2<D>(q, nd.lo, nd.hi) >= best) continue;
      if (nd.left < 0) {
        for (std::int32_t k = nd.begin; k < nd.end; ++k) {
          const std::int32_t id = order[static_cast<std::size_t>(k)];
          const double d = dist2_to(id);
          if (d < best || (d == best && id < best_id)) best = d, best_id = id;
        }
        continue;
      }
      const Node& l = nodes[static_cast<std::size_t>(nd.left)];
      const Node& r = nodes[static_cast<std::size_t>(nd.right)];
      const double dl = point_aabb_dist2<D>(q, l.lo, l.hi), dr = point_aabb_dist2<D>(q, r.lo, r.hi);
      // Push the farther first so the nearer is searched first.
      if (dl < dr) {
        stack[top++] = nd.right;
        stack[top++] = nd.left;
      } else {
        stack[top++] = nd.left;
        stack[top++] = nd.right;
      }
    }
    return {best, best_id};
  }

  // Calls f(i) for every primitive whose box overlaps [lo, hi] (closed).
  template <class F>
  void overlapping(const P<D>& lo, const P<D>& hi, F&& f) const {
    if (nodes.empty()) return;
    std::int32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top) {
      const Node& nd = nodes[static_cast<std::size_t>(stack[--top])];
      bool hit = true;
      for (int a = 0; a < D; ++a)
        if (nd.hi[a] < lo[a] || nd.lo[a] > hi[a]) hit = false;
      if (!hit) continue;
      if (nd.left < 0) {
        for (std::int32_t k = nd.begin; k < nd.end; ++k) f(order[static_cast<std::size_t>(k)]);
        continue;
      }
      stack[top++] = nd.left;
      stack[top++] = nd.right;
    }
  }

 private:
  std::int32_t build_node(std::int32_t b, std::int32_t e, const std::vector<P<D>>& lo, const std::vector<P<D>>& hi,
                          const std::vector<P<D>>& cen) {
    const auto id = static_cast<std::int32_t>(nodes.size());
    nodes.emplace_back();
    Node nd;
    nd.lo.fill(std::numeric_limits<double>::infinity());
    nd.hi.fill(-std::numeric_limits<double>::infinity());
    P<D> clo = nd.lo, chi = nd.hi;
    for (std::int32_t k = b; k < e; ++k) {
      const auto i = static_cast<std::size_t>(order[static_cast<std::size_t>(k)]);
      for (int a = 0; a < D; ++a) {
        nd.lo[a] = std::min(nd.lo[a], lo[i][a]);
        nd.hi[a] = std::max(nd.hi[a], hi[i][a]);
        clo[a] = std::min(clo[a], cen[i][a]);
        chi[a] = std::max(chi[a], cen[i][a]);
      }
    }
    if (e - b <= kLeafSize) {
      nd.begin = b, nd.end = e;
      nodes[static_cast<std::size_t>(id)] = nd;
      return id;
    }
    int axis = 0;
    for (int a = 1; a < D; ++a)
      if (chi[a] - clo[a] > chi[axis] - clo[axis]) axis = a;
    const std::int32_t m = b + (e - b) / 2;
    std::nth_element(order.begin() + b, order.begin() + m, order.begin() + e, [&](std::int32_t x, std::int32_t y) {
      const double cx = cen[static_cast<std::size_t>(x)][axis], cy = cen[static_cast<std::size_t>(y)][axis];
      return cx < cy || (cx == cy && x < y);
    });
    nodes[static_cast<std::size_t>(id)] = nd;
    const std::int32_t l = build_node(b, m, lo, hi, cen);
    const std::int32_t r = build_node(m, e, lo, hi, cen);
    nodes[static_cast<std::size_t>(id)].left = l;
    nodes[static_cast<std::size_t>(id)].right = r;
    return id;
  }
};

}  // namespace hord::geom
