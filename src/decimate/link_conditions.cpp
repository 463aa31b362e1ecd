#include "decimate/link_conditions.hpp"

#include <algorithm>
#include <iterator>

namespace hord::decimate {

namespace {

Key3 k3(std::int32_t x, std::int32_t y, std::int32_t z) {
  Key3 k{x, y, z};
  std::sort(k.begin(), k.end());
  return k;
}

template <class T>
void intersect(const std::vector<T>& a, const std::vector<T>& b, std::vector<T>& out) {
  out.clear();
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
}

// Link of v in K* = K plus a vertex omega coned over the boundary faces.
void tet_link(const State& s, const Star& st, std::vector<std::int32_t>& lv, std::vector<Key2>& le,
              std::vector<Key3>& lf) {
  lv.clear(), le.clear(), lf.clear();
  for (auto t : st.tets) {
    std::int32_t o[3];
    int k = 0;
    for (auto w : s.tets[static_cast<std::size_t>(t)])
      if (w != st.v) o[k++] = w;
    for (auto w : o) lv.push_back(w);
    lf.push_back(k3(o[0], o[1], o[2]));
  }
  for (const auto& f : st.faces) {
    le.push_back(k2(f.x, f.y));
    if (f.l1 == kOutside) {
      lv.push_back(kOmega);
      le.push_back(k2(f.x, kOmega));
      le.push_back(k2(f.y, kOmega));
      lf.push_back(k3(f.x, f.y, kOmega));
    }
  }
  sort_unique(lv);
  sort_unique(le);
  sort_unique(lf);
}

void remove_ab(std::vector<std::int32_t>& v, std::int32_t a, std::int32_t b) {
  v.erase(std::remove_if(v.begin(), v.end(), [&](std::int32_t x) { return x == a || x == b; }), v.end());
}

}  // namespace

// Lk(a) ∩ Lk(b) = Lk(ab) in K*.
bool tet_link_ok(const State& s, const Star& a, const Star& b, LinkScratch& w) {
  tet_link(s, a, w.va, w.ea, w.fa);
  tet_link(s, b, w.vb, w.eb, w.fb);
  // Lk(ab): from tetrahedra holding a and b (the other two vertices: an edge,
  // both vertices), and from boundary faces holding a and b (omega and the third vertex).
  w.lv.clear(), w.le.clear();
  for (auto t : a.tets) {
    const auto& c = s.tets[static_cast<std::size_t>(t)];
    if (!s.has(t, b.v)) continue;
    const auto o = off_edge(c, a.v, b.v);
    w.lv.push_back(o[0]);
    w.lv.push_back(o[1]);
    w.le.push_back(k2(o[0], o[1]));
  }
  for (const auto& f : a.faces)
    if (f.l1 == kOutside && (f.x == b.v || f.y == b.v)) {
      const std::int32_t third = f.x == b.v ? f.y : f.x;
      w.lv.push_back(third);
      w.lv.push_back(kOmega);
      w.le.push_back(k2(third, kOmega));
    }
  sort_unique(w.lv);
  sort_unique(w.le);
  intersect(w.va, w.vb, w.cv);
  remove_ab(w.cv, a.v, b.v);
  if (w.cv != w.lv) return false;
  intersect(w.ea, w.eb, w.ce);
  w.ce.erase(std::remove_if(w.ce.begin(), w.ce.end(),
                            [&](const Key2& e) { return e.first == a.v || e.first == b.v || e.second == a.v || e.second == b.v; }),
             w.ce.end());
  if (w.ce != w.le) return false;
  for (const auto& f : w.fa)
    if (std::binary_search(w.fb.begin(), w.fb.end(), f) && std::find(f.begin(), f.end(), a.v) == f.end() &&
        std::find(f.begin(), f.end(), b.v) == f.end())
      return false;
  return true;
}

namespace {
// Link of v in S* (S: the faces selected by `in`, omega coned over S's boundary edges).
void surface_link(const Star& st, const std::function<bool(const Face&)>& in, std::vector<std::int32_t>& lv,
                  std::vector<Key2>& le, std::vector<std::int32_t>& ends) {
  lv.clear(), le.clear(), ends.clear();
  for (const auto& f : st.faces)
    if (in(f)) {
      ends.push_back(f.x);
      ends.push_back(f.y);
      le.push_back(k2(f.x, f.y));
    }
  std::sort(ends.begin(), ends.end());
  // Edge (v, x) of S with one S triangle is on S's boundary.
  for (std::size_t i = 0; i < ends.size();) {
    std::size_t j = i + 1;
    while (j < ends.size() && ends[j] == ends[i]) ++j;
    lv.push_back(ends[i]);
    if (j - i == 1) {
      lv.push_back(kOmega);
      le.push_back(k2(ends[i], kOmega));
    }
    i = j;
  }
  sort_unique(lv);
  sort_unique(le);
}
}  // namespace

bool surface_link_ok(const Star& a, const Star& b, const std::function<bool(const Face&)>& in, LinkScratch& w) {
  surface_link(a, in, w.va, w.ea, w.tmp);
  surface_link(b, in, w.vb, w.eb, w.tmp);
  // Lk(ab) in S*: third vertices of S triangles through ab, omega if ab is on S's boundary.
  w.lv.clear();
  int n = 0;
  for (const auto& f : a.faces)
    if (in(f) && (f.x == b.v || f.y == b.v)) w.lv.push_back(f.x == b.v ? f.y : f.x), ++n;
  if (n == 1) w.lv.push_back(kOmega);
  sort_unique(w.lv);
  intersect(w.va, w.vb, w.cv);
  remove_ab(w.cv, a.v, b.v);
  if (w.cv != w.lv) return false;
  intersect(w.ea, w.eb, w.ce);
  for (const auto& e : w.ce)
    if (e.first != a.v && e.first != b.v && e.second != a.v && e.second != b.v) return false;
  return true;
}

bool region_link_ok(const State& s, const Star& a, const Star& b, std::int32_t label, LinkScratch& w) {
  // Inside the sub-complex, a face seen by one of its tetrahedra only is on its boundary.
  auto sub = [&](const Star& st, Star& out) {
    out.v = st.v;
    out.tets.clear();
    for (auto t : st.tets)
      if (s.lab[static_cast<std::size_t>(t)] == label) out.tets.push_back(t);
    faces_of(s, st.v, out.tets, out.faces, w.faces);
  };
  sub(a, w.sa);
  sub(b, w.sb);
  return tet_link_ok(s, w.sa, w.sb, w);
}

bool interfaces_stay_apart(const State& s, const Star& a, const Star& b) {
  // Across the two faces of a vanishing tetrahedron off ab, one side must
  // carry the tetrahedron's own label.
  for (auto t : a.tets) {
    const auto& c = s.tets[static_cast<std::size_t>(t)];
    if (!s.has(t, b.v)) continue;
    const auto o = off_edge(c, a.v, b.v);
    const std::int32_t l = s.lab[static_cast<std::size_t>(t)];
    auto across = [&](const Star& st) {
      const Key2 e = k2(o[0], o[1]);
      for (const auto& f : st.faces)
        if (f.x == e.first && f.y == e.second) return f.l0 == l ? f.l1 : f.l0;
      return kOutside;
    };
    if (across(a) != l && across(b) != l) return false;
  }
  return true;
}

bool junction_curve_ok(const State& s, const Star& a, const Star& b, const Stratum& sa) {
  auto curve = [&](const Star& st) {
    std::vector<std::int32_t> nb;
    for (const auto& f : st.faces) nb.push_back(f.x), nb.push_back(f.y);
    sort_unique(nb);
    std::vector<std::int32_t> out;
    for (auto x : nb)
      if (labels_around_edge(s, x, st) == sa.mats) out.push_back(x);
    return out;
  };
  const auto ca = curve(a), cb = curve(b);
  std::vector<std::int32_t> both;
  intersect(ca, cb, both);
  for (auto x : both)
    if (x != a.v && x != b.v) return false;
  return true;
}

bool boundary_links_ok(const State& s, const Star& a, const Star& b, const Stratum& sa, LinkScratch& w) {
  for (std::size_t i = 0; i < sa.mats.size(); ++i)
    for (std::size_t j = i + 1; j < sa.mats.size(); ++j) {
      const Key2 pr{sa.mats[i], sa.mats[j]};
      if (!surface_link_ok(a, b, [&](const Face& f) { return f.l0 != f.l1 && k2(f.l0, f.l1) == pr; }, w)) return false;
    }
  // Each material's region and its whole boundary complex keep their topology too.
  for (auto L : sa.mats) {
    if (L == kOutside) continue;
    if (!region_link_ok(s, a, b, L, w) ||
        !surface_link_ok(a, b, [&](const Face& f) { return f.l0 != f.l1 && (f.l0 == L || f.l1 == L); }, w))
      return false;
  }
  if (!interfaces_stay_apart(s, a, b)) return false;
  return sa.kind != kJunction || junction_curve_ok(s, a, b, sa);
}

}  // namespace hord::decimate
