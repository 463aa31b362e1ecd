#include "decimate/strata.hpp"

#include <algorithm>

namespace hord::decimate {

std::vector<std::int32_t> labels_around_edge(const State& s, std::int32_t b, const Star& a) {
  std::vector<std::int32_t> m;
  for (auto t : a.tets)
    if (s.has(t, b)) m.push_back(s.lab[static_cast<std::size_t>(t)]);
  for (const auto& f : a.faces)
    if ((f.x == b || f.y == b) && f.l1 == kOutside) m.push_back(kOutside);
  sort_unique(m);
  return m;
}

Stratum classify(const State& s, const Star& a) {
  Stratum st;
  for (auto t : a.tets) st.mats.push_back(s.lab[static_cast<std::size_t>(t)]);
  for (const auto& f : a.faces)
    if (f.l1 == kOutside) st.mats.push_back(kOutside);
  sort_unique(st.mats);
  if (st.mats.size() == 1) {
    st.kind = kInterior;
    return st;
  }
  if (st.mats.size() > 3) return st;
  // The link graph of the interface triangles around a.
  std::vector<std::pair<std::int32_t, std::int32_t>> links;
  for (const auto& f : a.faces)
    if (f.l0 != f.l1) links.emplace_back(f.x, f.y);
  std::vector<std::int32_t> ends;
  for (const auto& [x, y] : links) ends.push_back(x), ends.push_back(y);
  std::sort(ends.begin(), ends.end());
  std::vector<std::pair<std::int32_t, int>> deg;
  for (std::size_t i = 0; i < ends.size();) {
    std::size_t j = i;
    while (j < ends.size() && ends[j] == ends[i]) ++j;
    deg.emplace_back(ends[i], static_cast<int>(j - i));
    i = j;
  }
  // Connected link graph.
  std::vector<int> parent(deg.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x)
      x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  };
  auto id = [&](std::int32_t x) {
    return static_cast<int>(std::lower_bound(deg.begin(), deg.end(), std::make_pair(x, 0)) - deg.begin());
  };
  for (const auto& [x, y] : links) parent[static_cast<std::size_t>(find(id(x)))] = find(id(y));
  for (std::size_t i = 1; i < deg.size(); ++i)
    if (find(static_cast<int>(i)) != find(0)) return st;
  int deg3 = 0;
  for (const auto& [x, d] : deg) {
    if (d == 2) continue;
    if (d == 3) {
      ++deg3;
      continue;
    }
    return st;
  }
  if (st.mats.size() == 2 && deg3 == 0) {
    st.kind = kInterface;  // one closed fan of interface triangles: a disk around a
    return st;
  }
  if (st.mats.size() == 3 && deg3 == 2) {
    // Two junction edges, both with all three materials around them.
    int ok = 0;
    for (const auto& [x, d] : deg)
      if (d == 3 && labels_around_edge(s, x, a) == st.mats) ++ok;
    if (ok == 2) st.kind = kJunction;
  }
  return st;
}

bool stratum_allows(const State& s, const Star& a, std::int32_t b, const Stratum& sa, bool frozen) {
  if (sa.kind == kFixed || (sa.kind != kInterior && frozen)) return false;
  return sa.kind == kInterior || labels_around_edge(s, b, a) == sa.mats;
}

}  // namespace hord::decimate
