// A bounding-volume hierarchy over primitives given by their boxes, in flat
// arrays, for nearest-primitive and box-overlap queries. Built by recursive
// median splits on the longest axis; deterministic (the tree, each leaf's ids
// ascending, depends on the primitives alone). The tree's shape depends on
// the primitive count alone, so every node's index is known before it is built
// (preorder) and large halves are built in parallel with the same result.
#pragma once
#include <tbb/parallel_invoke.h>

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
    nodes.clear();
    if (n == 0) return;
    nodes.resize(static_cast<std::size_t>(node_count(n)));
    // Centres with their ids, moved by the splits: each node reads its own
    // contiguous range, not the primitives scattered through memory.
    std::vector<Item> items(lo.size());
    for (std::size_t i = 0; i < lo.size(); ++i) {
      items[i].id = static_cast<std::int32_t>(i);
      for (int a = 0; a < D; ++a) items[i].c[a] = 0.5 * (lo[i][a] + hi[i][a]);
    }
    build_node(0, 0, n, lo, hi, items);
  }

  // Nodes of the tree over n primitives: one leaf up to kLeafSize, else the
  // node and its two subtrees over floor(n/2) and ceil(n/2). Computed with
  // (count(m), count(m+1)) from m = floor(n/2) down, in O(log n).
  static std::int32_t node_count(std::int32_t n) {
    if (n <= 0) return 0;
    return count_pair(n).first;
  }

  // Calls visit(i) -> squared distance for primitives that may be nearer than
  // the current best; returns the best (squared distance, id), id -1 if empty.
  // A start (best, best_id), e.g. a neighbouring query's answer measured
  // from q, prunes from the first node; the distance returned is the same
  // (the least), the id among equally near ones may differ.
  template <class F>
  std::pair<double, std::int32_t> nearest(const P<D>& q, F&& dist2_to, double best = std::numeric_limits<double>::infinity(),
                                          std::int32_t best_id = -1) const {
    if (nodes.empty()) return {best, best_id};
    // Each node with its box's distance, computed once, when it is pushed.
    std::pair<std::int32_t, double> stack[128];
    int top = 0;
    stack[top++] = {0, point_aabb_dist2<D>(q, nodes[0].lo, nodes[0].hi)};
    while (top) {
      const auto [id_node, box] = stack[--top];
      if (box >= best) continue;
      const Node& nd = nodes[static_cast<std::size_t>(id_node)];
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
        stack[top++] = {nd.right, dr};
        stack[top++] = {nd.left, dl};
      } else {
        stack[top++] = {nd.left, dl};
        stack[top++] = {nd.right, dr};
      }
    }
    return {best, best_id};
  }

  // Is some primitive at a squared distance d2 with near(d2)? `near` must be
  // monotone (true at d2 implies true below it): a box is searched only if
  // near(its distance). Stops at the first such primitive: cheaper than
  // nearest() when the answer is yes.
  // `found` (optional) gets that primitive.
  template <class F, class Near>
  bool any_within(const P<D>& q, F&& dist2_to, Near&& near, std::int32_t* found = nullptr) const {
    if (nodes.empty()) return false;
    std::int32_t stack[128];
    int top = 0;
    if (!near(point_aabb_dist2<D>(q, nodes[0].lo, nodes[0].hi))) return false;
    stack[top++] = 0;
    while (top) {
      const Node& nd = nodes[static_cast<std::size_t>(stack[--top])];
      if (nd.left < 0) {
        for (std::int32_t k = nd.begin; k < nd.end; ++k)
          if (near(dist2_to(order[static_cast<std::size_t>(k)]))) {
            if (found) *found = order[static_cast<std::size_t>(k)];
            return true;
          }
        continue;
      }
      const Node& l = nodes[static_cast<std::size_t>(nd.left)];
      const Node& r = nodes[static_cast<std::size_t>(nd.right)];
      const double dl = point_aabb_dist2<D>(q, l.lo, l.hi), dr = point_aabb_dist2<D>(q, r.lo, r.hi);
      const bool nl = near(dl), nr = near(dr);
      // The nearer is searched first.
      if (dl < dr) {
        if (nr) stack[top++] = nd.right;
        if (nl) stack[top++] = nd.left;
      } else {
        if (nl) stack[top++] = nd.left;
        if (nr) stack[top++] = nd.right;
      }
    }
    return false;
  }

  // Calls f(i) for every primitive whose box overlaps [lo, hi] (closed), and
  // for the others of the leaves holding one: candidates, to test exactly.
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
  // Below this many primitives a subtree is built by the calling thread.
  static constexpr std::int32_t kParallelGrain = 1 << 14;

  static std::pair<std::int32_t, std::int32_t> count_pair(std::int32_t m) {
    auto direct = [](auto&& self, std::int32_t k) -> std::int32_t {
      return k <= kLeafSize ? 1 : 1 + self(self, k / 2) + self(self, k - k / 2);
    };
    if (m <= 4 * kLeafSize) return {direct(direct, m), direct(direct, m + 1)};
    const auto [c, c1] = count_pair(m / 2);  // count(k), count(k + 1), k = m / 2
    if (m % 2 == 0) return {1 + 2 * c, 1 + c + c1};  // count(2k), count(2k + 1)
    return {1 + c + c1, 1 + 2 * c1};                 // count(2k + 1), count(2k + 2)
  }

  struct Item {
    P<D> c;
    std::int32_t id;
  };

  // The node over items [b, e): a leaf (its ids ascending) or a split at the
  // median centre along the axis where the centres spread most (ties by id:
  // a total order, so the halves are the same sets whatever the order of the
  // range). Boxes are those of the node's primitives, leaves' from the
  // primitives and inner nodes' from their children.
  void build_node(std::int32_t id, std::int32_t b, std::int32_t e, const std::vector<P<D>>& lo, const std::vector<P<D>>& hi,
                  std::vector<Item>& items) {
    Node nd;
    nd.lo.fill(std::numeric_limits<double>::infinity());
    nd.hi.fill(-std::numeric_limits<double>::infinity());
    if (e - b <= kLeafSize) {
      std::sort(items.begin() + b, items.begin() + e, [](const Item& x, const Item& y) { return x.id < y.id; });
      for (std::int32_t k = b; k < e; ++k) {
        const auto i = static_cast<std::size_t>(items[static_cast<std::size_t>(k)].id);
        order[static_cast<std::size_t>(k)] = static_cast<std::int32_t>(i);
        for (int a = 0; a < D; ++a) nd.lo[a] = std::min(nd.lo[a], lo[i][a]), nd.hi[a] = std::max(nd.hi[a], hi[i][a]);
      }
      nd.begin = b, nd.end = e;
      nodes[static_cast<std::size_t>(id)] = nd;
      return;
    }
    P<D> clo = nd.lo, chi = nd.hi;
    for (std::int32_t k = b; k < e; ++k) {
      const auto& c = items[static_cast<std::size_t>(k)].c;
      for (int a = 0; a < D; ++a) clo[a] = std::min(clo[a], c[a]), chi[a] = std::max(chi[a], c[a]);
    }
    int axis = 0;
    for (int a = 1; a < D; ++a)
      if (chi[a] - clo[a] > chi[axis] - clo[axis]) axis = a;
    const std::int32_t m = b + (e - b) / 2;
    std::nth_element(items.begin() + b, items.begin() + m, items.begin() + e, [axis](const Item& x, const Item& y) {
      return x.c[axis] < y.c[axis] || (x.c[axis] == y.c[axis] && x.id < y.id);
    });
    nd.left = id + 1;
    nd.right = id + 1 + node_count(m - b);
    auto left = [&] { build_node(nd.left, b, m, lo, hi, items); };
    auto right = [&] { build_node(nd.right, m, e, lo, hi, items); };
    if (e - b >= kParallelGrain) {
      tbb::parallel_invoke(left, right);
    } else {
      left();
      right();
    }
    const Node& l = nodes[static_cast<std::size_t>(nd.left)];
    const Node& r = nodes[static_cast<std::size_t>(nd.right)];
    for (int a = 0; a < D; ++a) nd.lo[a] = std::min(l.lo[a], r.lo[a]), nd.hi[a] = std::max(l.hi[a], r.hi[a]);
    nodes[static_cast<std::size_t>(id)] = nd;
  }
};

}  // namespace hord::geom
