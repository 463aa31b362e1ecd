#include "surface/analysis_2d.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <unordered_map>

namespace hord::surface {

using octree::Lattice;
using octree::LinearTree;
using octree::Point;
using octree::RootedGrid;

std::size_t Analysis2::splits() const {
  std::size_t n = 0;
  for (char c : split) n += c != 0;
  return n;
}

Lattice<2> leaf_centre(const LinearTree<2>& t, std::size_t i) {
  const auto a = t.anchor(i);
  const std::int32_t s = t.leaf_size(i);
  return {2 * a[0] + s, 2 * a[1] + s};
}

SidePattern side_pattern(const RootedGrid<2>& g, int axis, const Point<2>& p, std::int32_t length, bool full) {
  const int t = 1 - axis;
  auto pair_at = [&](std::int32_t k) {
    Point<2> hi = p;
    hi[t] += k;
    Point<2> lo = hi;
    lo[axis] -= 1;
    return std::array<Label, 2>{g.at(lo), g.at(hi)};
  };
  SidePattern sp;
  const auto first = pair_at(0), last = pair_at(length - 1);
  int changes = 0;
  auto prev = first;
  for (std::int32_t k = 1; k < length; ++k) {
    const auto cur = pair_at(k);
    if (cur != prev) ++changes;
    prev = cur;
  }
  sp.ok = changes <= 1;
  auto lattice = [&](std::int32_t k) {
    Lattice<2> v{};
    v[axis] = 2 * p[axis];
    v[t] = 2 * (p[t] + k);
    return v;
  };
  sp.v[0] = lattice(0);
  if (first == last) {
    sp.n = 1;
    sp.v[1] = lattice(length);
    sp.pair[0] = first;
  } else if (full && length >= 2) {
    sp.n = 2;
    sp.v[1] = lattice(length / 2);
    sp.v[2] = lattice(length);
    sp.pair[0] = first;
    sp.pair[1] = last;
  } else {
    // Not a full side of the bigger leaf: no midpoint (a quarter point of that
    // leaf); the change moves to the lower end.
    sp.n = 1;
    sp.v[1] = lattice(length);
    sp.pair[0] = last;
  }
  return sp;
}

namespace {

// The 2D single manifold condition on the pixels of a two-label leaf: no pinch
// vertex inside, each label one 4-connected piece, and two label changes along
// the ring of boundary pixels (so the interface inside is one open chain).
bool pixels_form_one_chain(const RootedGrid<2>& g, const Point<2>& a, std::int32_t s) {
  std::vector<Label> px(static_cast<std::size_t>(s) * static_cast<std::size_t>(s));
  auto at = [&](std::int32_t x, std::int32_t y) -> Label& {
    return px[static_cast<std::size_t>(y) * static_cast<std::size_t>(s) + static_cast<std::size_t>(x)];
  };
  for (std::int32_t y = 0; y < s; ++y)
    for (std::int32_t x = 0; x < s; ++x) at(x, y) = g.at({a[0] + x, a[1] + y});
  for (std::int32_t y = 1; y < s; ++y)
    for (std::int32_t x = 1; x < s; ++x) {
      const Label p00 = at(x - 1, y - 1), p10 = at(x, y - 1), p01 = at(x - 1, y), p11 = at(x, y);
      if (p00 == p11 && p10 == p01 && p00 != p10) return false;
    }
  // 4-connected components: exactly one per label (two labels).
  std::vector<char> seen(px.size(), 0);
  std::vector<std::int32_t> stack;
  int components = 0;
  for (std::int32_t start = 0; start < s * s; ++start) {
    if (seen[static_cast<std::size_t>(start)]) continue;
    if (++components > 2) return false;
    const Label l = px[static_cast<std::size_t>(start)];
    stack.assign(1, start);
    seen[static_cast<std::size_t>(start)] = 1;
    while (!stack.empty()) {
      const std::int32_t k = stack.back();
      stack.pop_back();
      const std::int32_t x = k % s, y = k / s;
      const std::int32_t nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
      for (const auto& n : nb) {
        if (n[0] < 0 || n[1] < 0 || n[0] >= s || n[1] >= s) continue;
        const std::int32_t q = n[1] * s + n[0];
        if (seen[static_cast<std::size_t>(q)] || px[static_cast<std::size_t>(q)] != l) continue;
        seen[static_cast<std::size_t>(q)] = 1;
        stack.push_back(q);
      }
    }
  }
  // The ring of boundary pixels, counter-clockwise.
  std::vector<Label> ring;
  for (std::int32_t x = 0; x < s; ++x) ring.push_back(at(x, 0));
  for (std::int32_t y = 1; y < s; ++y) ring.push_back(at(s - 1, y));
  for (std::int32_t x = s - 2; x >= 0; --x) ring.push_back(at(x, s - 1));
  for (std::int32_t y = s - 2; y >= 1; --y) ring.push_back(at(0, y));
  int changes = 0;
  for (std::size_t k = 0; k < ring.size(); ++k) changes += ring[k] != ring[(k + 1) % ring.size()];
  return changes == 2;
}

struct LeafResult {
  std::vector<Piece2> cycle;
  bool split = false;
  int reason = 0;  // 1 materials, 2 sides, 3 arcs, 4 manifold
};

LeafResult analyse_leaf(const LinearTree<2>& t, const RootedGrid<2>& g, const octree::LabelSet& ls, std::size_t i) {
  LeafResult r;
  const Point<2> a = t.anchor(i);
  const std::int32_t s = t.leaf_size(i);
  bool sides_ok = true;
  // bottom (+x), right (+y), top (-x), left (-y)
  for (int side = 0; side < 4; ++side) {
    const int n = side % 2 == 0 ? 1 : 0;  // normal axis
    const int tx = 1 - n;                 // tangent axis
    const bool far = side == 1 || side == 2;  // the side at a[n] + s: the leaf is below it
    Point<2> corner = a;
    if (far) corner[n] += s;
    Point<2> probe = corner;
    if (!far) probe[n] -= 1;
    const std::int64_t j = t.find_near_or_none(probe, i);
    const std::int32_t js = j >= 0 ? t.leaf_size(static_cast<std::size_t>(j)) : 0;
    struct Sub {
      Point<2> p;
      std::int32_t len;
      bool full;
      std::int64_t across;
    };
    std::vector<Sub> subs;
    if (j >= 0 && js < s) {
      for (int h = 0; h < 2; ++h) {
        Point<2> p = corner;
        p[tx] += h * (s / 2);
        Point<2> q = probe;
        q[tx] += h * (s / 2);
        subs.push_back({p, s / 2, false, t.find_near_or_none(q, i)});
      }
    } else {
      subs.push_back({corner, s, j < 0 || js == s, j});
    }
    const bool reverse = side >= 2;
    if (reverse) std::reverse(subs.begin(), subs.end());
    for (const auto& sub : subs) {
      const SidePattern sp = side_pattern(g, n, sub.p, sub.len, sub.full);
      if (!sp.ok && sub.len == s) sides_ok = false;
      std::vector<Piece2> pcs;
      for (int k = 0; k < sp.n; ++k) {
        const auto& pr = sp.pair[static_cast<std::size_t>(k)];
        Piece2 pc;
        pc.from = sp.v[static_cast<std::size_t>(k)];
        pc.to = sp.v[static_cast<std::size_t>(k + 1)];
        pc.inner = far ? pr[0] : pr[1];
        pc.outer = far ? pr[1] : pr[0];
        pc.side_length = sub.len;
        pc.across = sub.across;
        if (reverse) std::swap(pc.from, pc.to);
        pcs.push_back(pc);
      }
      if (reverse) std::reverse(pcs.begin(), pcs.end());
      r.cycle.insert(r.cycle.end(), pcs.begin(), pcs.end());
    }
  }
  if (t.levels[i] == 0) return r;  // one pixel: exact
  if (ls.n >= 3) {
    r.split = true, r.reason = 1;
  } else if (!sides_ok) {
    r.split = true, r.reason = 2;
  } else if (ls.n == 2) {
    int changes = 0;
    for (std::size_t k = 0; k < r.cycle.size(); ++k) changes += r.cycle[k].inner != r.cycle[(k + 1) % r.cycle.size()].inner;
    if (changes != 2)
      r.split = true, r.reason = 3;
    else if (!pixels_form_one_chain(g, a, s))
      r.split = true, r.reason = 4;
  }
  return r;
}

}  // namespace

Analysis2 analyse_2d(const LinearTree<2>& t, const RootedGrid<2>& g, const octree::LabelPyramid<2>& pyramid) {
  Analysis2 an;
  const std::size_t n = t.size();
  an.leaf_labels.resize(n);
  std::vector<LeafResult> res(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    an.leaf_labels[i] = pyramid.query(t.anchor(i), t.levels[i]);
    res[i] = analyse_leaf(t, g, an.leaf_labels[i], i);
  });
  an.split.assign(n, 0);
  an.first.resize(n + 1);
  std::size_t total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    an.first[i] = static_cast<std::uint32_t>(total);
    total += res[i].cycle.size();
  }
  an.first[n] = static_cast<std::uint32_t>(total);
  an.pieces.resize(total);
  for (std::size_t i = 0; i < n; ++i) {
    std::copy(res[i].cycle.begin(), res[i].cycle.end(), an.pieces.begin() + an.first[i]);
    if (!res[i].split) continue;
    an.split[i] = 1;
    switch (res[i].reason) {
      case 1: ++an.reasons.materials; break;
      case 2: ++an.reasons.sides; break;
      case 3: ++an.reasons.arcs; break;
      default: ++an.reasons.manifold; break;
    }
  }
  return an;
}

LatticeSurface2 build_surface_2d(const LinearTree<2>& t, const Analysis2& an) {
  LatticeSurface2 S;
  std::unordered_map<std::uint64_t, std::int32_t> index;
  auto id = [&](const Lattice<2>& p) {
    const std::uint64_t k = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(p[1])) << 32) | static_cast<std::uint32_t>(p[0]);
    auto [it, fresh] = index.emplace(k, static_cast<std::int32_t>(S.points.size()));
    if (fresh) S.points.push_back(p);
    return it->second;
  };
  auto add = [&](const Lattice<2>& p, const Lattice<2>& q, Label right, Label left, std::array<std::int64_t, 2> owners) {
    // Segment p -> q with `right` on its right-hand side (where its normal points) and `left` on the left.
    if (right > left)
      S.segments.push_back({id(p), id(q)});
    else
      S.segments.push_back({id(q), id(p)});
    S.sides.push_back({std::min(left, right), std::max(left, right)});
    S.owners.push_back(owners);
  };
  for (std::size_t i = 0; i < t.size(); ++i) {
    const std::size_t b = an.first[i], e = an.first[i + 1], m = e - b;
    const auto c = leaf_centre(t, i);
    const std::int32_t s = t.leaf_size(i);
    for (std::size_t k = 0; k < m; ++k) {
      const Piece2& cur = an.pieces[b + k];
      const Piece2& prev = an.pieces[b + (k + m - 1) % m];
      // Spoke c -> cur.from: prev's sector lies on its right.
      if (prev.inner != cur.inner) add(c, cur.from, prev.inner, cur.inner, {static_cast<std::int64_t>(i), -1});
      // A side piece, once: the leaf keeps it on its left, the outside on its right.
      if (cur.inner != cur.outer && (cur.across < 0 || cur.inner < cur.outer)) {
        const std::int64_t own = cur.side_length == s ? static_cast<std::int64_t>(i) : -1;
        const std::int64_t other =
            cur.across >= 0 && t.leaf_size(static_cast<std::size_t>(cur.across)) == cur.side_length ? cur.across : -1;
        add(cur.from, cur.to, cur.outer, cur.inner, {own, other});
      }
    }
  }
  return S;
}

}  // namespace hord::surface
