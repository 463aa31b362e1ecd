#include "octree/linear_tree.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>

namespace hord::octree {

template <int D>
std::size_t LinearTree<D>::find(const Point<D>& p) const {
  const std::uint64_t k = morton<D>(p);
  auto it = std::upper_bound(keys.begin(), keys.end(), k);
  return static_cast<std::size_t>(it - keys.begin()) - 1;
}

template <int D>
std::size_t LinearTree<D>::find_near(const Point<D>& p, std::size_t hint) const {
  const std::uint64_t k = morton<D>(p);
  const std::size_t n = keys.size();
  std::size_t lo, hi;  // answer in [lo, hi): the last leaf with key <= k
  if (keys[hint] <= k) {
    std::size_t step = 1;
    lo = hint;
    while (lo + step < n && keys[lo + step] <= k) lo += step, step <<= 1;
    hi = std::min(n, lo + step);
  } else {
    std::size_t step = 1;
    hi = hint;
    while (hi >= step && keys[hi - step] > k) hi -= step, step <<= 1;
    lo = hi >= step ? hi - step : 0;
  }
  auto it = std::upper_bound(keys.begin() + static_cast<std::ptrdiff_t>(lo), keys.begin() + static_cast<std::ptrdiff_t>(hi), k);
  return static_cast<std::size_t>(it - keys.begin()) - 1;
}

template <int D>
LinearTree<D> make_root(int root_level) {
  LinearTree<D> t;
  t.root_level = root_level;
  t.keys = {0};
  t.levels = {static_cast<std::uint8_t>(root_level)};
  return t;
}

template <int D>
LinearTree<D> split_leaves(const LinearTree<D>& tree, const std::vector<char>& split) {
  LinearTree<D> out;
  out.root_level = tree.root_level;
  std::size_t n = 0;
  for (std::size_t i = 0; i < tree.size(); ++i) n += (split[i] && tree.levels[i] > 0) ? (1u << D) : 1u;
  out.keys.reserve(n);
  out.levels.reserve(n);
  for (std::size_t i = 0; i < tree.size(); ++i) {
    if (!split[i] || tree.levels[i] == 0) {
      out.keys.push_back(tree.keys[i]);
      out.levels.push_back(tree.levels[i]);
      continue;
    }
    const int cl = tree.levels[i] - 1;
    // Children in Morton order: key + c * (child volume).
    const std::uint64_t step = std::uint64_t(1) << (D * cl);
    for (std::uint64_t c = 0; c < (1u << D); ++c) {
      out.keys.push_back(tree.keys[i] + c * step);
      out.levels.push_back(static_cast<std::uint8_t>(cl));
    }
  }
  return out;
}

namespace {
// Probe points just outside leaf i in every direction of {-1,0,1}^D \ {0}.
template <int D, class F>
void for_each_neighbour_probe(const LinearTree<D>& t, std::size_t i, F&& f) {
  const Point<D> a = t.anchor(i);
  const std::int32_t s = t.leaf_size(i);
  const int total = D == 3 ? 27 : 9;
  for (int c = 0; c < total; ++c) {
    int r = c;
    Point<D> p{};
    bool zero = true;
    for (int ax = 0; ax < D; ++ax) {
      const int d = r % 3 - 1;
      r /= 3;
      zero &= d == 0;
      p[ax] = d < 0 ? a[ax] - 1 : (d > 0 ? a[ax] + s : a[ax]);
    }
    if (zero || !t.inside_root(p)) continue;
    f(p);
  }
}
}  // namespace

template <int D>
std::size_t balance_after_split(LinearTree<D>& tree, std::vector<char>& fresh) {
  std::size_t total = 0;
  std::vector<char> probe = fresh;  // the leaves to probe from
  while (true) {
    std::vector<std::uint32_t> seeds;
    for (std::size_t i = 0; i < tree.size(); ++i)
      if (probe[i]) seeds.push_back(static_cast<std::uint32_t>(i));
    std::vector<char> split(tree.size(), 0);
    std::vector<char> hit(tree.size(), 0);  // a leaf that found a too coarse neighbour
    std::atomic<bool> any{false};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, seeds.size(), 256), [&](const auto& r) {
      for (std::size_t k = r.begin(); k != r.end(); ++k) {
        const std::size_t i = seeds[k];
        const int l = tree.levels[i];
        for_each_neighbour_probe<D>(tree, i, [&](const Point<D>& p) {
          const std::size_t j = tree.find_near(p, i);
          if (tree.levels[j] > l + 1) {
            __atomic_store_n(&split[j], 1, __ATOMIC_RELAXED);
            hit[i] = 1;
            any.store(true, std::memory_order_relaxed);
          }
        });
      }
    });
    if (!any) break;
    std::size_t n = 0;
    for (char c : split) n += c != 0;
    total += n;
    // New fresh flags: children of split leaves, plus the previous fresh ones.
    // Probed next: the children, and the leaves that saw a violation (a
    // neighbour three or more levels coarser is still too coarse after one
    // split). The others are done: splits only make their neighbours finer,
    // never coarser, so probing them again (as this did before) finds nothing.
    std::vector<char> next, next_probe;
    next.reserve(tree.size() + n * ((1u << D) - 1));
    next_probe.reserve(next.capacity());
    for (std::size_t i = 0; i < tree.size(); ++i) {
      if (split[i] && tree.levels[i] > 0) {
        next.insert(next.end(), std::size_t(1) << D, 1);
        next_probe.insert(next_probe.end(), std::size_t(1) << D, 1);
      } else {
        next.push_back(fresh[i]);
        next_probe.push_back(hit[i]);
      }
    }
    tree = split_leaves(tree, split);
    fresh = std::move(next);
    probe = std::move(next_probe);
  }
  return total;
}

template <int D>
std::size_t balance(LinearTree<D>& tree) {
  std::vector<char> fresh(tree.size(), 1);  // every leaf may violate the balance
  return balance_after_split(tree, fresh);
}

template <int D>
bool is_balanced(const LinearTree<D>& tree) {
  for (std::size_t i = 0; i < tree.size(); ++i) {
    bool ok = true;
    for_each_neighbour_probe<D>(tree, i, [&](const Point<D>& p) {
      if (tree.levels[tree.find_near(p, i)] > tree.levels[i] + 1) ok = false;
    });
    if (!ok) return false;
  }
  return true;
}

template struct LinearTree<2>;
template struct LinearTree<3>;
template <int D>
std::vector<std::int64_t> kept_leaves(const LinearTree<D>& before, const LinearTree<D>& after) {
  std::vector<std::int64_t> out(before.size(), -1);
  // Both trees are in key order and a key is the anchor's: one merge.
  for (std::size_t i = 0, j = 0; i < after.size(); ++i) {
    while (j < before.size() && before.keys[j] < after.keys[i]) ++j;
    if (j < before.size() && before.keys[j] == after.keys[i] && before.levels[j] == after.levels[i])
      out[j] = static_cast<std::int64_t>(i);
  }
  return out;
}

template std::vector<std::int64_t> kept_leaves(const LinearTree<2>&, const LinearTree<2>&);
template std::vector<std::int64_t> kept_leaves(const LinearTree<3>&, const LinearTree<3>&);
template LinearTree<2> make_root<2>(int);
template LinearTree<3> make_root<3>(int);
template LinearTree<2> split_leaves(const LinearTree<2>&, const std::vector<char>&);
template LinearTree<3> split_leaves(const LinearTree<3>&, const std::vector<char>&);
template std::size_t balance(LinearTree<2>&);
template std::size_t balance(LinearTree<3>&);
template std::size_t balance_after_split(LinearTree<2>&, std::vector<char>&);
template std::size_t balance_after_split(LinearTree<3>&, std::vector<char>&);
template bool is_balanced(const LinearTree<2>&);
template bool is_balanced(const LinearTree<3>&);

}  // namespace hord::octree
