#include "decimate/fidelity_witnesses.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstdlib>

#include "check/face_blocks.hpp"
#include "check/validity.hpp"
#include "geometry/bvh.hpp"
#include "geometry/distance.hpp"

namespace hord::decimate {

using detail::engine::BoxPiece;
using detail::engine::FacetTargets;
using detail::engine::SimplexPiece;

namespace {

// Squared distance from q to the mesh triangle t (u-space).
double tri_dist2(const State& s, const Vec<3>& q, const TriKey& t) {
  return geom::point_triangle_dist2(q, s.u(t.a), s.u(t.b), s.u(t.c));
}

std::vector<std::array<std::int64_t, 3>> ipoints_of(const std::vector<Vec<3>>& pts) {
  std::vector<std::array<std::int64_t, 3>> ip(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (int a = 0; a < 3; ++a) ip[i][a] = std::llround(pts[i][a] * detail::kPredicateScale);
  return ip;
}

// Targets made of a few triangles (by vertex ids of the current mesh).
FacetTargets<3> small_targets(const State& s, const std::vector<TriKey>& tris) {
  std::vector<Vec<3>> uniq;
  std::vector<detail::MeshFacet<3>> facets;
  std::vector<std::int32_t> ids;
  // Shared vertices must share ids for coplanar partners: merge by position.
  auto id = [&](std::int32_t v) {
    const auto p = s.u(v);
    for (std::size_t j = 0; j < uniq.size(); ++j)
      if (uniq[j] == p) return static_cast<std::int32_t>(j);
    uniq.push_back(p);
    return static_cast<std::int32_t>(uniq.size() - 1);
  };
  for (const auto& t : tris) {
    ids.push_back(static_cast<std::int32_t>(facets.size()));
    facets.push_back({0, 0, {id(t.a), id(t.b), id(t.c)}});
  }
  FacetTargets<3> ft;
  ft.build(facets, ids, uniq, ipoints_of(uniq), 0.0);
  return ft;
}

// Is face r within `bound` of the single triangle t? The distance to a
// triangle is convex, so its maximum over a lattice piece is at a corner: this
// is exactly what the engine decides with one target, without building one.
bool certified_by_one(const State& s, const geom::BoxFace<3>& r, const TriKey& t, double bound) {
  const auto A = s.u(t.a);
  const auto B = s.u(t.b);
  const auto C = s.u(t.c);
  bool ok = true;
  detail::for_each_lattice_piece<3>(r, [&](const geom::BoxFace<3>& q) {
    if (!ok) return;
    const auto piece = BoxPiece<3>::from(q);
    for (const auto& c : piece.c)
      if (std::sqrt(geom::point_triangle_dist2(c, A, B, C)) > bound) {
        ok = false;
        return;
      }
  });
  return ok;
}

}  // namespace

std::vector<WitnessUnit> witness_units(const std::vector<detail::ImageFace<3>>& faces, const std::vector<std::int32_t>& ids,
                                       const detail::engine::FaceTargets<3>& T, const Vec<3>& scale, double h_im) {
  // Only where one triangle of the fill (a voxel or less across) can be
  // within the bound of a whole block: blocks certified by more than one
  // triangle are split (certify in setup), and at h(I,M) = 1 voxel every
  // block of aal was, at twice the setup's cost.
  std::array<bool, 3> blockable{};
  for (int a = 0; a < 3; ++a) blockable[static_cast<std::size_t>(a)] = h_im >= 2 * std::max(scale[(a + 1) % 3], scale[(a + 2) % 3]);
  std::vector<WitnessUnit> units = detail::face_blocks<3>(faces, ids, T, blockable);
  for (auto& u : units)  // positions in ids -> reference faces
    for (auto& f : u.faces)
      if (f >= 0) f = ids[static_cast<std::size_t>(f)];
  return units;
}

std::size_t FidelityWitnesses::bytes() const {
  std::size_t b = entries_.capacity() * sizeof(WitnessEntry) + entries_of_.bytes() + frozen_.capacity();
  for (const auto& [l, t] : image_)
    b += t.axis.capacity() * sizeof(t.axis[0]) + t.pos.capacity() * sizeof(t.pos[0]) +
         t.members.size() * 32 + t.bvh.nodes.capacity() * sizeof(t.bvh.nodes[0]) + t.bvh.order.capacity() * 4;
  return b;
}

geom::BoxFace<3> FidelityWitnesses::entry_rect(std::int32_t face, int span) const {
  const auto& f = ref_->faces[static_cast<std::size_t>(face)];
  geom::BoxFace<3> r = ref_->rect(f);
  for (int b = 0; b < 3; ++b)
    if (b != f.axis) r.hi[b] = static_cast<double>(f.p[b] + span) * ref_->scale[b];
  return r;
}

// Keeps the witnesses that can matter (within bound + diameter of the
// entry's faces), nearest first, at most kWitnesses; true if a prefix of 1, 2
// or all of them certifies the faces (the shortest: fewer witnesses, fewer
// re-certifications).
bool FidelityWitnesses::certify_entry(const State& s, std::int32_t face, int span, std::vector<TriKey>& cand,
                                      std::array<TriKey, kWitnesses>& out, std::int8_t& n) const {
  const auto rect = entry_rect(face, span);
  const auto centre = BoxPiece<3>::from(rect).centre();
  // Triangles farther than the bound plus the block's diameter from its
  // centre cannot certify any point of it.
  const double reach = h_im_ + span * ref_->face_diameter() + 1e-9;
  std::vector<std::pair<double, TriKey>> d;
  d.reserve(cand.size());
  for (const auto& t : cand) {
    const double x = tri_dist2(s, centre, t);
    if (x <= reach * reach) d.emplace_back(x, t);
  }
  if (d.empty()) return false;
  // The nearest (ties by key) usually certifies alone: no sorting then.
  auto nearer = [](const auto& x, const auto& y) { return x.first < y.first || (x.first == y.first && x.second < y.second); };
  const double limit = detail::certify_limit(h_im_);
  const auto best = *std::min_element(d.begin(), d.end(), nearer);
  if (certified_by_one(s, rect, best.second, limit)) {
    n = 1;
    out[0] = best.second;
    return true;
  }
  // The kWitnesses nearest distinct ones, in order.
  std::sort(d.begin(), d.end(), nearer);
  d.erase(std::unique(d.begin(), d.end(), [](const auto& x, const auto& y) { return x.second == y.second; }), d.end());
  if (d.size() > static_cast<std::size_t>(kWitnesses)) d.resize(kWitnesses);
  std::vector<TriKey> w;
  for (const auto& [x, t] : d) w.push_back(t);
  // Necessary for any prefix: every corner of the face within the limit of
  // one of the kept triangles. A corner beyond it fails the engine on every
  // prefix (it bounds the distance at corners from below), so refuse before
  // building targets (on liver at H=1 this cut the cost of an h(I,M) refusal
  // by about 12 %). The margin covers rounding between the two computations.
  for (const auto& c : BoxPiece<3>::from(rect).c) {
    double nearest2 = std::numeric_limits<double>::infinity();
    for (const auto& t : w)
      nearest2 = std::min(nearest2, tri_dist2(s, c, t));
    if (std::sqrt(nearest2) > limit + 1e-7) return false;
  }
  std::vector<std::pair<BoxPiece<3>, int>> stack;
  for (std::size_t k : {std::size_t(2), w.size()}) {
    if (k > w.size() || k < 2) continue;
    const std::vector<TriKey> prefix(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(k));
    if (!detail::engine::certify_face<3>(rect, small_targets(s, prefix), limit, 1e-3, stack)) continue;
    n = static_cast<std::int8_t>(k);
    for (std::size_t j = 0; j < k; ++j) out[j] = prefix[j];
    return true;
  }
  return false;
}

// certify_entry's first try, found without gathering every triangle within
// reach: the nearest triangle to the face's centre (ties: the lowest key, as
// there; `tl` is sorted by key, so ids order like keys), when it lies within
// h(I,M) (then every triangle tied with it is within reach, so certify_entry
// would pick the same one) and certifies the face alone.
bool FidelityWitnesses::nearest_certifies(const State& s, const geom::BoxFace<3>& rect, const geom::Bvh<3>& bvh,
                                          const std::vector<TriKey>& tl, TriKey& out) const {
  const auto centre = BoxPiece<3>::from(rect).centre();
  auto dist2 = [&](const TriKey& t) {
    return tri_dist2(s, centre, t);
  };
  const auto [d2, id] = bvh.nearest(centre, [&](std::int32_t t) { return dist2(tl[static_cast<std::size_t>(t)]); });
  if (id < 0 || d2 > h_im_ * h_im_) return false;
  // The search prunes boxes at the best distance: gather the ties.
  const double r = std::sqrt(d2) + 1e-9;
  geom::P<3> lo = centre, hi = centre;
  for (int x = 0; x < 3; ++x) lo[x] -= r, hi[x] += r;
  double best = std::numeric_limits<double>::infinity();
  std::int32_t best_id = -1;
  bvh.overlapping(lo, hi, [&](std::int32_t t) {
    const double d = dist2(tl[static_cast<std::size_t>(t)]);
    if (d < best || (d == best && t < best_id)) best = d, best_id = t;
  });
  out = tl[static_cast<std::size_t>(best_id)];
  return certified_by_one(s, rect, out, detail::certify_limit(h_im_));
}

namespace {
// The distinct vertices of an entry's witnesses, sorted; returns how many.
using WitnessVertices = std::array<std::int32_t, 3 * kWitnesses>;
int witness_vertices(const WitnessEntry& e, WitnessVertices& out) {
  int n = 0;
  for (int k = 0; k < e.n; ++k) {
    const auto& w = e.w[static_cast<std::size_t>(k)];
    for (auto v : {w.a, w.b, w.c}) out[static_cast<std::size_t>(n++)] = v;
  }
  std::sort(out.begin(), out.begin() + n);
  return static_cast<int>(std::unique(out.begin(), out.begin() + n) - out.begin());
}
bool holds(const WitnessVertices& vs, int n, std::int32_t v) { return std::binary_search(vs.begin(), vs.begin() + n, v); }
}  // namespace

void FidelityWitnesses::add_refs(std::int32_t id) {
  WitnessVertices vs;
  const int n = witness_vertices(entries_[static_cast<std::size_t>(id)], vs);
  for (int k = 0; k < n; ++k) entries_of_.add(static_cast<std::size_t>(vs[static_cast<std::size_t>(k)]), id);
}

void FidelityWitnesses::setup(const State& s, const std::vector<LabelledFace>& faces, const detail::FidelityReference<3>& ref,
                              double h_im, double h_mi, Label background) {
  auto clock = [] { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); };
  const double t_start = clock();
  ref_ = &ref;
  h_im_ = h_im, h_mi_ = h_mi;
  background_ = background;
  std::map<std::int32_t, std::vector<std::int32_t>> faces_of_material;
  for (std::size_t i = 0; i < ref.faces.size(); ++i) {
    const auto& f = ref.faces[i];
    for (std::int32_t l : {static_cast<std::int32_t>(f.below), static_cast<std::int32_t>(f.above)})
      if (is_material(l)) faces_of_material[l].push_back(static_cast<std::int32_t>(i));
  }
  const bool profile = std::getenv("HORD_PROFILE") != nullptr;
  const double t0 = clock();
  // The materials are independent: their targets, and below their witnesses,
  // are built in parallel, then committed in label order (deterministic).
  std::vector<std::pair<std::int32_t, const std::vector<std::int32_t>*>> mats;
  for (const auto& [l, ids] : faces_of_material) mats.emplace_back(l, &ids);
  std::vector<detail::engine::FaceTargets<3>*> targets;
  for (const auto& [l, ids] : mats) targets.push_back(&image_[l]);
  tbb::parallel_for(std::size_t(0), mats.size(), [&](std::size_t m) {
    targets[m]->build(ref.faces, *mats[m].second, ref.grid.dims, ref.scale, &ref.grid, static_cast<Label>(mats[m].first), background);
  });
  const double t1 = clock();
  // The boundary triangles of each material in the filled mesh, each once,
  // sorted by key (the order of `faces`).
  std::map<std::int32_t, std::vector<TriKey>> tris;
  for (const auto& f : faces)
    for (std::int32_t l : {f.l0, f.l1})
      if (is_material(l)) tris[l].push_back(f.t);
  const double t2 = clock();
  entries_of_.init(s.pts.size());
  frozen_.assign(s.pts.size(), 0);
  // One certificate per unit: a block of 2 x 2 faces of the material where
  // there is one (witness_units), else a face. A block its witnesses do not
  // certify is certified face by face, as every face was before blocks.
  struct Certified {
    WitnessEntry e;
    bool ok = false;
    std::vector<TriKey> fallback;  // a face no small witness set certifies: the triangles it needs
  };
  struct Result {
    std::vector<WitnessUnit> units;
    std::vector<Certified> cert;                  // per unit
    std::vector<std::vector<Certified>> faces;    // per unit: its faces', when a block failed
  };
  std::vector<Result> results(mats.size());
  tbb::parallel_for(std::size_t(0), mats.size(), [&](std::size_t m) {
    const std::int32_t l = mats[m].first;
    const std::vector<std::int32_t>& ids = *mats[m].second;
    const auto& tl = tris[l];
    // BVH over this material's triangles to find candidates near each face.
    std::vector<geom::P<3>> lo(tl.size()), hi(tl.size());
    for (std::size_t k = 0; k < tl.size(); ++k) {
      const auto a = s.u(tl[k].a);
      const auto b = s.u(tl[k].b);
      const auto c = s.u(tl[k].c);
      for (int x = 0; x < 3; ++x) lo[k][x] = std::min({a[x], b[x], c[x]}), hi[k][x] = std::max({a[x], b[x], c[x]});
    }
    geom::Bvh<3> bvh;
    bvh.build(lo, hi);
    auto certify = [&](std::int32_t face, int span) {
      Certified out;
      const auto rect = entry_rect(face, span);
      out.e = WitnessEntry{l, face, {}, 0, static_cast<std::uint8_t>(span)};
      if (nearest_certifies(s, rect, bvh, tl, out.e.w[0])) {
        out.e.n = 1;
        out.ok = true;
        return out;
      }
      geom::P<3> qlo = rect.lo, qhi = rect.hi;
      for (int x = 0; x < 3; ++x) qlo[x] -= h_im + 1e-9, qhi[x] += h_im + 1e-9;
      std::vector<TriKey> cand;
      bvh.overlapping(qlo, qhi, [&](std::int32_t t) { cand.push_back(tl[static_cast<std::size_t>(t)]); });
      out.ok = certify_entry(s, face, span, cand, out.e.w, out.e.n) && (span == 1 || out.e.n == 1);
      if (!out.ok && span == 1) out.fallback = std::move(cand);
      return out;
    };
    auto& R = results[m];
    R.units = witness_units(ref.faces, ids, *targets[m], ref.scale, h_im);
    R.cert.resize(R.units.size());
    R.faces.resize(R.units.size());
    tbb::parallel_for(std::size_t(0), R.units.size(), [&](std::size_t k) {
      const WitnessUnit& u = R.units[k];
      R.cert[k] = certify(u.faces[0], u.span);
      if (R.cert[k].ok || u.span == 1) return;
      for (auto f : u.faces) R.faces[k].push_back(certify(f, 1));
    });
  });
  const double t3 = clock();
  std::size_t certified = 0;
  for (const auto& R : results)
    for (std::size_t k = 0; k < R.units.size(); ++k) {
      certified += R.cert[k].ok;
      for (const auto& c : R.faces[k]) certified += c.ok;
    }
  entries_.reserve(certified);
  auto keep = [&](const Certified& c) {
    if (!c.ok) {
      // Certified only by many triangles: keep them all still.
      for (const auto& t : c.fallback)
        frozen_[static_cast<std::size_t>(t.a)] = frozen_[static_cast<std::size_t>(t.b)] = frozen_[static_cast<std::size_t>(t.c)] = 1;
      return;
    }
    const auto id = static_cast<std::int32_t>(entries_.size());
    entries_.push_back(c.e);
    add_refs(id);
  };
  for (auto& R : results) {
    for (std::size_t k = 0; k < R.units.size(); ++k) {
      if (R.cert[k].ok || R.units[k].span == 1) keep(R.cert[k]);
      for (const auto& c : R.faces[k]) keep(c);
    }
    R = {};
  }
  if (profile)
    std::fprintf(stderr, "  fidelity setup: targets %.2f s, triangles %.2f s, witnesses %.2f s, commit %.2f s (before: %.2f s)\n", t1 - t0,
                 t2 - t1, t3 - t2, clock() - t3, t0 - t_start);
}

bool FidelityWitnesses::mesh_to_image_ok(const State& s, const std::vector<MovedTriangle>& moved) const {
  // No memo of certified triangles: since an edge popped twice in a row is
  // tried once, a moved triangle is almost never certified twice (aal: 1.2 K
  // of 1.74 M; liver at H = 1: 3.1 K of 1.10 M), and the per-thread cache
  // that remembered them (512 KB each) only took room in the caches.
  thread_local std::vector<std::pair<SimplexPiece<3>, int>> stack;
  // Per material, the face that last certified a piece on this thread:
  // tested first (consecutive attempts are mostly neighbours). It changes the
  // cost, never the answer (certify_piece); a stale one is just a face.
  struct Hint {
    std::int32_t material = -1, face = -1;
  };
  thread_local std::array<Hint, 64> hints;
  const double limit = detail::certify_limit(h_mi_);
  for (const auto& [t, ls] : moved)
    for (auto l : ls) {
      if (!is_material(l)) continue;
      SimplexPiece<3> piece;
      piece.c = {s.u(t.a), s.u(t.b), s.u(t.c)};
      auto it = image_.find(l);
      if (it == image_.end()) return false;
      Hint& h = hints[static_cast<std::size_t>(l) % hints.size()];
      if (h.material != l) h = {l, -1};
      if (!detail::engine::certify_piece<3>(piece, it->second, limit, 1e-3, stack, &h.face)) return false;
    }
  return true;
}

Tri FidelityWitnesses::image_to_mesh(const State& s, std::int32_t a, const Star& b, const std::vector<MovedTriangle>& moved,
                                     const Region& r, std::vector<std::pair<std::int32_t, WitnessEntry>>& updates,
                                     std::int32_t* failed) const {
  updates.clear();
  std::vector<std::int32_t> affected(entries_of_.begin(static_cast<std::size_t>(a)), entries_of_.end(static_cast<std::size_t>(a)));
  sort_unique(affected);
  // The entries that lose a witness, up to the first one with a witness
  // outside the region (it is edited only by the block whose region holds all
  // its witnesses): those are certified again, and the answer is no if one
  // fails, else unknown if there was such an entry, else yes. Which fails
  // first does not change the answer, so the entry that failed last time for
  // a (`failed`) is tried first: it usually fails again.
  thread_local std::vector<std::int32_t> todo;
  todo.clear();
  bool outside = false;
  for (auto id : affected) {
    const WitnessEntry& e = entries_[static_cast<std::size_t>(id)];
    bool hit = false, inside = true;
    for (int k = 0; k < e.n; ++k) {
      const auto& w = e.w[static_cast<std::size_t>(k)];
      hit |= w.a == a || w.b == a || w.c == a;
      for (auto v : {w.a, w.b, w.c}) inside &= r.contains(s.pts[static_cast<std::size_t>(v)]);
    }
    if (!hit) continue;
    if (!inside) {
      outside = true;
      break;
    }
    todo.push_back(id);
  }
  std::vector<TriKey> cand;
  // The triangles of a material after the collapse around b: the moved ones
  // and b's own (not through a), gathered once per material of the attempt
  // (its entries share them; the order of candidates changes no answer).
  thread_local std::vector<std::pair<std::int32_t, std::vector<TriKey>>> around;
  std::size_t n_around = 0;
  auto around_b = [&](std::int32_t material) -> const std::vector<TriKey>& {
    for (std::size_t k = 0; k < n_around; ++k)
      if (around[k].first == material) return around[k].second;
    if (n_around == around.size()) around.emplace_back();
    auto& [m, list] = around[n_around++];
    m = material;
    list.clear();
    for (const auto& [t, ls] : moved)
      if (ls[0] == material || ls[1] == material) list.push_back(t);
    for (const auto& f : b.faces)
      if (f.l0 != f.l1 && (f.l0 == material || f.l1 == material) && f.x != a && f.y != a) list.push_back(tri_key(b.v, f.x, f.y));
    return list;
  };
  auto recertify = [&](std::int32_t id, WitnessEntry& ne) {
    const WitnessEntry& e = entries_[static_cast<std::size_t>(id)];
    cand.clear();
    for (int k = 0; k < e.n; ++k) {
      const auto& w = e.w[static_cast<std::size_t>(k)];
      if (w.a != a && w.b != a && w.c != a) cand.push_back(w);
    }
    const auto& shared = around_b(e.material);
    cand.insert(cand.end(), shared.begin(), shared.end());
    ne = e;
    return certify_entry(s, e.face, e.span, cand, ne.w, ne.n);
  };
  std::size_t first = 0;  // where the remembered entry was: it is certified first
  if (failed && *failed >= 0) {
    const auto it = std::find(todo.begin(), todo.end(), *failed);
    if (it != todo.end()) first = static_cast<std::size_t>(it - todo.begin()), std::rotate(todo.begin(), it, it + 1);
  }
  for (auto id : todo) {
    WitnessEntry ne;
    if (!recertify(id, ne)) {
      if (failed) *failed = id;
      return Tri::no;
    }
    updates.emplace_back(id, ne);
  }
  if (first > 0) std::rotate(updates.begin(), updates.begin() + 1, updates.begin() + static_cast<std::ptrdiff_t>(first) + 1);  // entry order
  return outside ? Tri::unknown : Tri::yes;
}

void FidelityWitnesses::commit(const std::vector<std::pair<std::int32_t, WitnessEntry>>& updates, std::int32_t a) {
  // Each list holds exactly the entries with a witness through its vertex
  // (it held every entry that ever had one, each time it got one: on aal the
  // lists grew from 29 to 159 MB during the decimation, and every attempt
  // read the stale entries).
  for (const auto& [id, ne] : updates) {
    WitnessVertices before, after;
    const int nb = witness_vertices(entries_[static_cast<std::size_t>(id)], before), na = witness_vertices(ne, after);
    for (int k = 0; k < nb; ++k) {
      const std::int32_t v = before[static_cast<std::size_t>(k)];
      if (v != a && !holds(after, na, v)) entries_of_.remove(static_cast<std::size_t>(v), id);
    }
    for (int k = 0; k < na; ++k) {
      const std::int32_t v = after[static_cast<std::size_t>(k)];
      if (!holds(before, nb, v)) entries_of_.add(static_cast<std::size_t>(v), id);
    }
    entries_[static_cast<std::size_t>(id)] = ne;
  }
  entries_of_.clear(static_cast<std::size_t>(a));  // a is gone
}

}  // namespace hord::decimate
