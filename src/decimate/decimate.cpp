// The decimation driver (HORD §3.3): half-edge collapses, shortest edges
// first, each accepted only if every rule holds (quality_rule, strata,
// link_conditions, fidelity_witnesses, single_manifold, embedding).
//
// Parallel and deterministic. Space is cut into cubic blocks of B voxels,
// coloured by the parity of their index along each axis (8 colours). A block
// moves only vertices inside its cube, and a collapse may read and edit only
// the block's region: the cube grown by B/2 on every side. Two blocks of one
// colour are a block apart, so their regions are disjoint and they run at the
// same time; each block works sequentially in a fixed order, so the result
// does not depend on the thread count or the scheduling. A collapse that
// reaches outside its region is deferred ("frozen" at the block interface);
// the next sweep shifts the blocks by B/2, then B doubles, until one block
// covers everything. A block maps onto an MPI rank holding a piece of a
// partitioned octree; the shifted sweeps are the interface passes.
#include "decimate/decimate.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <x86intrin.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <queue>
#include <tuple>

#include "decimate/compact.hpp"
#include "decimate/embedding.hpp"
#include "decimate/fidelity_witnesses.hpp"
#include "decimate/edge_length_rule.hpp"
#include "decimate/link_conditions.hpp"
#include "decimate/mesh_state.hpp"
#include "decimate/quality_rule.hpp"
#include "decimate/quiet_blocks.hpp"
#include "decimate/single_manifold.hpp"
#include "decimate/strata.hpp"

namespace hord::decimate {

namespace {

enum Outcome : int { kAccepted, kQuality, kStratum, kLink, kEmbedding, kMeshToImage, kImageToMesh, kManifold, kEdgeLength, kDeferred, kOutcomes };

// Per-thread scratch and counters.
struct Worker {
  Star a, b;
  FaceScratch faces;
  LinkScratch link;
  std::vector<MovedTriangle> moved;
  std::vector<std::pair<std::int32_t, WitnessEntry>> updates;
  std::vector<std::int32_t> leaves, nb;
  // A block's queue of edges (length^2, lower end, higher end): the first
  // push, sorted once, and a heap of the edges pushed after collapses. One
  // 128-bit word per edge, ordered as the triple (all three are
  // non-negative): two word compares where the tuple's three-way compare
  // was a quarter of the driver's own time, in the heap's sift-down.
  __extension__ typedef unsigned __int128 Item;
  static Item item(std::int64_t len2, std::int32_t lo, std::int32_t hi) {
    return (static_cast<Item>(static_cast<std::uint64_t>(len2)) << 64) | (static_cast<Item>(static_cast<std::uint32_t>(lo)) << 32) |
           static_cast<std::uint32_t>(hi);
  }
  std::vector<Item> first, heap;
  std::vector<std::uint32_t> mark;  // per vertex, == epoch when seen (edges_of)
  std::uint32_t epoch = 0;
  std::array<std::int64_t, kOutcomes> count{};
  std::int64_t repeats = 0;  // edges popped again right after themselves, not tried again
  std::array<std::uint64_t, kOutcomes> cycles{};
  // Cycles per step of the attempts that got that far (HORD_PROFILE).
  std::array<std::uint64_t, 12> step{};
  std::array<std::int64_t, 12> reached{};  // attempts that completed the step
  std::uint64_t t = 0;
  // The driver's own cycles (HORD_PROFILE): whole blocks, their first push
  // (and its sort, and how many edges), the pushes after accepted collapses
  // (the rest: pops, edge checks, the timers).
  std::uint64_t block_cycles = 0, first_cycles = 0, sort_cycles = 0, first_items = 0, push_cycles = 0;
  void lap(int k) {
    const std::uint64_t now = __rdtsc();
    step[static_cast<std::size_t>(k)] += now - t;
    ++reached[static_cast<std::size_t>(k)];
    t = now;
  }
};

struct Decimator {
  State s;
  const Input& in;
  const Options& opt;
  QualityRule quality;
  EdgeLengthRule edge_length;
  FidelityWitnesses fidelity;
  LeafMemberships leaves;
  OuterBoundary outer;
  std::vector<std::int32_t> hint;     // per vertex: the tetrahedron that failed its last quality test
  std::vector<std::int32_t> failed_entry;  // per vertex: the witness entry that failed its last h(I,M) test
  std::vector<char> dead;
  std::vector<std::uint64_t> changed;  // per vertex: when its star last changed (phase << 32 | step)
  std::vector<std::uint64_t> tried;    // per vertex: when its edges were last all tried
  std::vector<char> deferred;          // per vertex: an edge of it was deferred in the current phase
  // Per vertex: at least its longest edge (L∞, half voxels), saturating at
  // kFar (a byte per vertex: a bound is only compared with block margins).
  static constexpr std::int32_t kFar = 255;
  std::vector<std::uint8_t> reach;
  Stats st;
  tbb::enumerable_thread_specific<Worker> workers;

  Decimator(fill::LatticeTets& m, const Input& input, const Options& o) : in(input), opt(o), quality(o.angle), edge_length(EdgeLengthRule::at_most(o.max_edge)) {
    s.pts = std::move(m.points);
    s.tets = std::move(m.tets);
    s.lab.assign(m.labels.begin(), m.labels.end());
    m.labels = {};
    s.alive.assign(s.tets.size(), 1);
    for (int a = 0; a < 3; ++a) s.u0[static_cast<std::size_t>(a)] = static_cast<double>(in.rooted->origin[a]);
    {
      std::vector<std::int32_t> degree(s.pts.size(), 0);
      for (const auto& c : s.tets)
        for (auto v : c) ++degree[static_cast<std::size_t>(v)];
      s.inc.init(degree);
    }
    for (std::size_t t = 0; t < s.tets.size(); ++t)
      for (auto v : s.tets[t]) s.inc.add(static_cast<std::size_t>(v), static_cast<std::int32_t>(t));
    hint.assign(s.pts.size(), -1);
    failed_entry.assign(s.pts.size(), -1);
    dead.assign(s.pts.size(), 0);
    changed.assign(s.pts.size(), 1);  // > tried: every vertex starts as a candidate
    tried.assign(s.pts.size(), 0);
    deferred.assign(s.pts.size(), 0);
    reach.assign(s.pts.size(), 0);
    tbb::parallel_for(std::size_t(0), s.pts.size(), [&](std::size_t v) {
      std::int32_t r = 0;
      for (const std::int32_t* p = s.inc.begin(v); p != s.inc.end(v); ++p)
        for (auto x : s.tets[static_cast<std::size_t>(*p)]) r = std::max(r, linf(static_cast<std::int32_t>(v), x));
      reach[v] = static_cast<std::uint8_t>(std::min(r, kFar));
    });
  }

  std::int32_t linf(std::int32_t a, std::int32_t b) const {
    const auto& p = s.pts[static_cast<std::size_t>(a)];
    const auto& q = s.pts[static_cast<std::size_t>(b)];
    return std::max({std::abs(p[0] - q[0]), std::abs(p[1] - q[1]), std::abs(p[2] - q[2])});
  }

  bool is_material(std::int32_t l) const { return l != kOutside && l != static_cast<std::int32_t>(opt.background); }

  bool star_inside(const Star& x, const Region& r) const {
    if (r.everything) return true;
    // The star lies within the vertex's reach (an upper bound of its edges'
    // L∞ lengths): a box that fits in the region answers without reading the
    // star's points (most stars, most of the time).
    const auto R = static_cast<std::int32_t>(reach[static_cast<std::size_t>(x.v)]);
    if (R < kFar) {
      const L3& p = s.pts[static_cast<std::size_t>(x.v)];
      bool fits = true;
      for (int k = 0; k < 3; ++k) fits &= p[k] - R >= r.lo[k] && p[k] + R < r.hi[k];
      if (fits) return true;
    }
    for (auto t : x.tets)
      for (auto v : s.tets[static_cast<std::size_t>(t)])
        if (!r.contains(s.pts[static_cast<std::size_t>(v)])) return false;
    return true;
  }

  // One attempt: a moves to b. Reads and edits only inside region r.
  Outcome try_collapse(Worker& w, std::int32_t a, std::int32_t b, const Region& r, std::uint64_t stamp) {
    if (!r.contains(s.pts[static_cast<std::size_t>(b)])) return kDeferred;
    w.t = __rdtsc();
    // Without an edge bound (whose refusals come first) the remembered
    // tetrahedron is tested before a's star is built: most attempts end there.
    const bool early = !edge_length.active();
    if (early && remembered_tet_refuses(s, a, b, quality, hint[static_cast<std::size_t>(a)])) return kQuality;
    w.a.build_tets(s, a);
    if (!new_edges_ok(s, w.a, b, edge_length)) return kEdgeLength;
    if (!moved_tets_ok(s, w.a, b, quality, hint[static_cast<std::size_t>(a)], early)) return kQuality;
    w.lap(0);
    w.a.build_faces(s, w.faces);
    const Stratum sa = classify(s, w.a);
    if (!stratum_allows(s, w.a, b, sa, fidelity.frozen(a))) return kStratum;
    w.lap(1);
    w.b.build(s, b, w.faces);
    if (!star_inside(w.a, r) || !star_inside(w.b, r)) return kDeferred;
    w.lap(2);
    if (!tet_link_ok(s, w.a, w.b, w.link)) return kLink;
    w.lap(3);
    const bool boundary = sa.kind != kInterior;
    if (boundary && !boundary_links_ok(s, w.a, w.b, sa, w.link)) return kLink;
    w.lap(4);
    if (boundary) {
      w.moved.clear();
      for (const auto& f : w.a.faces)
        if (f.l0 != f.l1 && f.x != b && f.y != b) w.moved.push_back({tri_key(b, f.x, f.y), {f.l0, f.l1}});
      // The three rules below are pure, and the attempt is refused if one
      // refuses, deferred if h(I,M) cannot decide here (an entry reaches
      // outside the region) and none refuses: the outcome does not depend on
      // their order, so each attempt takes the cheaper one. The single
      // manifold rule first: it is cheaper and refuses thirty times as many
      // (aal-half: 8 K cycles per pass, 41 K refusals, against 24 K for both
      // distances and 1.4 K refusals); but h(I,M) first for a vertex that
      // failed it before (it usually fails again, at its remembered entry:
      // on aal upsampled 2x, 192 K of 230 K refusals, after the manifold rule
      // had cost 27 K cycles each). And h(I,M) before h(M,I): on aal
      // upsampled 2x it refuses three times as many attempts (177 K against
      // 63 K), after h(M,I) had cost 59 K cycles each.
      std::int32_t& failed = failed_entry[static_cast<std::size_t>(a)];
      const bool im_first = failed >= 0;
      Tri im = Tri::unknown;
      auto image_to_mesh_refuses = [&] {
        im = fidelity.image_to_mesh(s, a, w.b, w.moved, r, w.updates, &failed);
        if (im == Tri::no) return true;
        w.lap(6);  // only attempts that pass count as having reached it
        return false;
      };
      if (im_first && image_to_mesh_refuses()) return kImageToMesh;
      leaves.union_of(a, b, w.leaves);
      if (opt.single_manifold && !single_manifold(*in.tree, *in.rooted, w.leaves, sa.mats, opt.background)) return kManifold;
      w.lap(7);
      if (!im_first && image_to_mesh_refuses()) return kImageToMesh;
      if (!fidelity.mesh_to_image_ok(s, w.moved)) return kMeshToImage;
      w.lap(5);
      if (im == Tri::unknown) return kDeferred;
    }
    const bool on_outer = std::find(sa.mats.begin(), sa.mats.end(), kOutside) != sa.mats.end();
    if (on_outer) {
      if (!no_fold(s, a, b, w.a)) return kEmbedding;
      w.lap(8);
      for (const auto& f : w.a.faces)
        if (f.l1 == kOutside && f.x != b && f.y != b) {
          const Tri c = outer.clash(s, tri_key(b, f.x, f.y), a, r);
          if (c == Tri::unknown) return kDeferred;
          if (c == Tri::yes) return kEmbedding;
        }
      w.lap(9);
    }
    // Commit.
    if (on_outer) outer.update_for_collapse(s, w.a, b, r);
    apply_collapse(s, w.a, b);
    if (boundary) {
      fidelity.commit(w.updates, a);
      leaves.assign(b, w.leaves);
    }
    dead[static_cast<std::size_t>(a)] = 1;
    // Every vertex of b's new star has a changed star (w.nb: b's neighbours,
    // which the driver then pushes).
    edges_of(w, b, w.nb);
    changed[static_cast<std::size_t>(b)] = stamp;
    for (auto x : w.nb) {
      changed[static_cast<std::size_t>(x)] = stamp;
      // Edges only appear at b: the reach bounds stay upper bounds.
      const std::int32_t d = linf(b, x);
      const auto rd = static_cast<std::uint8_t>(std::min(d, kFar));
      reach[static_cast<std::size_t>(b)] = std::max(reach[static_cast<std::size_t>(b)], rd);
      reach[static_cast<std::size_t>(x)] = std::max(reach[static_cast<std::size_t>(x)], rd);
    }
    w.lap(10);
    return kAccepted;
  }

  Outcome timed(Worker& w, std::int32_t a, std::int32_t b, const Region& r, std::uint64_t stamp) {
    const std::uint64_t t0 = __rdtsc();
    const Outcome o = try_collapse(w, a, b, r, stamp);
    w.cycles[o] += __rdtsc() - t0;
    ++w.count[o];
    return o;
  }

  // The neighbours of v (unsorted, each once; the order follows v's tetrahedra).
  void edges_of(Worker& w, std::int32_t v, std::vector<std::int32_t>& out) const {
    out.clear();
    if (w.mark.size() != s.pts.size()) w.mark.assign(s.pts.size(), 0), w.epoch = 0;
    if (++w.epoch == 0) std::fill(w.mark.begin(), w.mark.end(), 0), w.epoch = 1;
    for (const std::int32_t* p = s.inc.begin(static_cast<std::size_t>(v)); p != s.inc.end(static_cast<std::size_t>(v)); ++p)
      if (s.alive[static_cast<std::size_t>(*p)])
        for (auto x : s.tets[static_cast<std::size_t>(*p)])
          if (x != v && w.mark[static_cast<std::size_t>(x)] != w.epoch) w.mark[static_cast<std::size_t>(x)] = w.epoch, out.push_back(x);
  }

  std::int64_t len2(std::int32_t a, std::int32_t b) const {
    const auto& p = s.pts[static_cast<std::size_t>(a)];
    const auto& q = s.pts[static_cast<std::size_t>(b)];
    std::int64_t d = 0;
    for (int k = 0; k < 3; ++k) d += std::int64_t(p[k] - q[k]) * (p[k] - q[k]);
    return d;
  }

  bool is_edge(std::int32_t a, std::int32_t b) const {
    for (const std::int32_t* p = s.inc.begin(static_cast<std::size_t>(a)); p != s.inc.end(static_cast<std::size_t>(a)); ++p)
      if (s.alive[static_cast<std::size_t>(*p)] && s.has(*p, b)) return true;
    return false;
  }

  // One block: its vertices (sorted), its cube and region. Shortest edges
  // first; an edge with both ends in the cube moves the higher index first.
  // What a block did: edges in its first push, vertices deferred, collapses accepted.
  struct BlockResult {
    std::size_t pushed = 0, deferred = 0;
    std::int64_t accepted = 0;
  };
  BlockResult process_block(Worker& w, const std::vector<std::int32_t>& verts, const Region& cube, const Region& r,
                            std::uint64_t phase) {
    BlockResult out;
    // Shortest first, ties by ends: the order of one priority queue of every
    // push, kept as the sorted first push merged with a heap of the later
    // ones (the heap of all of them was a third of the driver's own time,
    // mostly cache misses).
    using Item = Worker::Item;
    auto& first = w.first;
    auto& heap = w.heap;
    first.clear(), heap.clear();
    const std::uint64_t start = phase << 32;
    std::uint64_t step = 0;
    auto in_cube = [&](std::int32_t v) { return cube.contains(s.pts[static_cast<std::size_t>(v)]); };
    // w.nb holds v's neighbours already after an accepted collapse into v
    // (its commit listed them, and nothing changed since).
    auto push_edges = [&](std::int32_t v, bool all, bool listed = false) {
      if (!listed) edges_of(w, v, w.nb);
      for (auto x : w.nb) {
        if (!r.contains(s.pts[static_cast<std::size_t>(x)])) {
          deferred[static_cast<std::size_t>(v)] = 1;  // the neighbour is another block's
          continue;
        }
        if (in_cube(x) && x < v && all) continue;  // pushed from x's side
        if (!all || changed[static_cast<std::size_t>(v)] > tried[static_cast<std::size_t>(v)] ||
            changed[static_cast<std::size_t>(x)] > tried[static_cast<std::size_t>(v)] ||
            (in_cube(x) && (changed[static_cast<std::size_t>(v)] > tried[static_cast<std::size_t>(x)] ||
                            changed[static_cast<std::size_t>(x)] > tried[static_cast<std::size_t>(x)])))
        {
          const Item e = Worker::item(len2(v, x), std::min(v, x), std::max(v, x));
          if (all) {
            first.push_back(e);
          } else {
            heap.push_back(e);
            std::push_heap(heap.begin(), heap.end(), std::greater<Item>());
          }
        }
      }
    };
    const std::uint64_t b0 = __rdtsc();
    for (auto v : verts) deferred[static_cast<std::size_t>(v)] = 0;
    for (auto v : verts) push_edges(v, true);
    for (auto v : verts) tried[static_cast<std::size_t>(v)] = start;
    const std::uint64_t b1 = __rdtsc();
    std::sort(first.begin(), first.end());
    w.first_cycles += __rdtsc() - b0;
    w.sort_cycles += __rdtsc() - b1;
    w.first_items += first.size();
    out.pushed = first.size();
    std::size_t next = 0;
    // An edge pushed again while still queued comes out twice in a row: the
    // second is skipped. Nothing changed in between (had the first been
    // accepted, an end would be dead), and the rules are pure, so it would
    // repeat the first's outcome. On aal 3.1 M such repeats had both ends
    // alive; skipping them made the per-vertex memo of refusals redundant
    // (it saved 5.6 M attempts, then 31 K).
    Item prev = ~Item(0);
    while (next < first.size() || !heap.empty()) {
      Item e;
      if (!heap.empty() && (next == first.size() || heap.front() < first[next])) {
        std::pop_heap(heap.begin(), heap.end(), std::greater<Item>());
        e = heap.back();
        heap.pop_back();
      } else {
        e = first[next++];
      }
      if (opt.skip_repeats && e == prev) {
        ++w.repeats;
        continue;
      }
      prev = e;
      const auto x = static_cast<std::int32_t>(static_cast<std::uint32_t>(e >> 32));
      const auto y = static_cast<std::int32_t>(static_cast<std::uint32_t>(e));
      if (dead[static_cast<std::size_t>(x)] || dead[static_cast<std::size_t>(y)] || !is_edge(x, y)) continue;
      // The higher index moves first (deterministic), then the other; only vertices of the cube move.
      std::int32_t from = y, to = x;
      bool ok = false;
      for (int k = 0; k < 2 && !ok; ++k) {
        if (k == 1) std::swap(from, to);
        if (!in_cube(from)) continue;
        const Outcome o = timed(w, from, to, r, start | ++step);
        if (o == kDeferred) deferred[static_cast<std::size_t>(from)] = 1;
        ok = o == kAccepted;
      }
      if (ok) {
        ++out.accepted;
        const std::uint64_t q0 = __rdtsc();
        push_edges(to, false, true);
        w.push_cycles += __rdtsc() - q0;
      }
    }
    // A vertex with a deferred edge stays a candidate for the next sweep.
    for (auto v : verts)
      if (deferred[static_cast<std::size_t>(v)]) tried[static_cast<std::size_t>(v)] = 0, ++out.deferred;
    w.block_cycles += __rdtsc() - b0;
    return out;
  }

  static double wall() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

  void run() {
    const double w0 = wall();
    const std::uint64_t c0 = __rdtsc();
    std::vector<LabelledFace> faces = labelled_faces(s);  // freed once both setups have read it
    fidelity.setup(s, faces, *in.ref, opt.h_im, opt.h_mi, opt.background);
    const std::uint64_t c1 = __rdtsc();
    leaves.setup(s, *in.tree);
    const std::uint64_t c2 = __rdtsc();
    const int root_level = in.tree->root_level;
    const std::int32_t root_half = std::int32_t(2) << root_level;  // root size in half voxels
    std::int32_t block = std::min<std::int32_t>(opt.block_voxels, std::max(1, root_half / 2));
    // Outer-boundary cells must divide the region bounds (multiples of the block size in half voxels).
    const std::int32_t cell = std::min<std::int32_t>(8, block);
    outer.build(s, faces, root_level, cell);
    faces = {};
    const std::uint64_t c3 = __rdtsc();
    std::uint64_t phase = 0;
    double pass_start = wall();
    std::vector<std::vector<std::int32_t>> bucket;
    std::vector<BucketSummary> summary;
    std::vector<std::size_t> quiet_ids;
    std::vector<BlockResult> results;
    std::uint64_t idle_cycles = 0;  // thread cycles of the phases outside blocks (HORD_PROFILE)
    const bool profile = std::getenv("HORD_PROFILE") != nullptr;
    const int lanes = std::max(1, tbb::this_task_arena::max_concurrency());
    for (;; block *= 2) {
      const bool whole = 2 * block >= root_half;  // one block covers the root: no regions
      for (int sweep = 0;; ++sweep) {
        std::int64_t accepted = 0, visited = 0, quiet = 0, attempts = 0;
        for (int k = 0; k < kOutcomes; ++k) attempts -= total(k);
        for (int shift = 0; shift < (whole ? 1 : 2); ++shift) {
          // Blocks of 2*block half voxels, origin shifted by `block` on the odd sweep.
          const std::int32_t side = 2 * block, off = shift ? block : 0;
          const std::int32_t nb = (root_half + off + side - 1) / side + 1;
          auto block_of = [&](const L3& p, int k) { return (p[k] + off) / side; };
          bucket.assign(static_cast<std::size_t>(nb) * static_cast<std::size_t>(nb) * static_cast<std::size_t>(nb), {});
          summary.assign(bucket.size(), {});
          for (std::size_t v = 0; v < s.pts.size(); ++v) {
            if (dead[v]) continue;
            const auto& p = s.pts[v];
            const std::size_t id = static_cast<std::size_t>(block_of(p, 0)) +
                                   static_cast<std::size_t>(nb) * (static_cast<std::size_t>(block_of(p, 1)) +
                                                                   static_cast<std::size_t>(nb) * static_cast<std::size_t>(block_of(p, 2)));
            bucket[id].push_back(static_cast<std::int32_t>(v));
            summary[id].add(changed[v], tried[v], reach[v]);
          }
          for (int colour = 0; colour < (whole ? 1 : 8); ++colour) {
            ++phase;
            std::vector<std::size_t> ids;
            for (std::size_t id = 0; id < bucket.size(); ++id) {
              if (bucket[id].empty()) continue;
              const std::size_t bx = id % static_cast<std::size_t>(nb), by = (id / static_cast<std::size_t>(nb)) % static_cast<std::size_t>(nb),
                                bz = id / (static_cast<std::size_t>(nb) * static_cast<std::size_t>(nb));
              const int c = static_cast<int>((bx & 1) | ((by & 1) << 1) | ((bz & 1) << 2));
              if (!whole && c != colour) continue;
              if (opt.skip_quiet_blocks &&
                  block_is_quiet(summary, nb, static_cast<std::int32_t>(bx), static_cast<std::int32_t>(by), static_cast<std::int32_t>(bz),
                                 whole ? std::numeric_limits<std::int32_t>::max() : std::min(block, kFar - 1))) {
                ++quiet;
                if (opt.check_quiet_blocks) quiet_ids.push_back(id);
                continue;
              }
              ids.push_back(id);
            }
            visited += static_cast<std::int64_t>(ids.size());
            // The test's check: the quiet blocks are visited after all, and must do nothing.
            const std::size_t n_busy = ids.size();
            ids.insert(ids.end(), quiet_ids.begin(), quiet_ids.end());
            quiet_ids.clear();
            // Largest blocks first, each thread taking the next: a phase of a
            // few dozen blocks ends with fewer stragglers (the order of the
            // blocks of a phase does not change the mesh: their regions are
            // disjoint).
            std::stable_sort(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(n_busy),
                             [&](std::size_t x, std::size_t y) { return bucket[x].size() > bucket[y].size(); });
            results.assign(ids.size(), {});
            const std::int64_t before = total(kAccepted);
            std::uint64_t busy0 = 0;
            if (profile) workers.combine_each([&](const Worker& x) { busy0 += x.block_cycles; });
            const std::uint64_t ph0 = __rdtsc();
            std::atomic<std::size_t> next{0};
            const auto run_block = [&](std::size_t i) {
              const std::size_t id = ids[i];
              const std::int32_t bx = static_cast<std::int32_t>(id % static_cast<std::size_t>(nb));
              const std::int32_t by = static_cast<std::int32_t>((id / static_cast<std::size_t>(nb)) % static_cast<std::size_t>(nb));
              const std::int32_t bz = static_cast<std::int32_t>(id / (static_cast<std::size_t>(nb) * static_cast<std::size_t>(nb)));
              Region cube, region;
              cube.everything = region.everything = whole;
              const std::int32_t o[3] = {bx * side - off, by * side - off, bz * side - off};
              for (int k = 0; k < 3; ++k) {
                cube.lo[k] = o[k], cube.hi[k] = o[k] + side;
                region.lo[k] = o[k] - block, region.hi[k] = o[k] + side + block;
              }
              results[i] = process_block(workers.local(), bucket[id], cube, region, phase);
            };
            const int n_lanes = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(lanes), ids.size()));
            tbb::parallel_for(0, n_lanes, [&](int) {
              for (std::size_t i = next++; i < ids.size(); i = next++) run_block(i);
            }, tbb::simple_partitioner());
            // A block that collapsed changed stars anywhere in its region: the
            // 27 buckets around it are no longer quiet in this shift's later phases.
            for (std::size_t i = 0; i < ids.size(); ++i) {
              if (i >= n_busy && (results[i].pushed || results[i].deferred)) ++st.quiet_misjudged;
              if (!results[i].accepted) continue;
              const auto id = static_cast<std::int32_t>(ids[i]);
              const std::int32_t bx = id % nb, by = (id / nb) % nb, bz = id / (nb * nb);
              for (std::int32_t z = std::max(0, bz - 1); z <= std::min(nb - 1, bz + 1); ++z)
                for (std::int32_t y = std::max(0, by - 1); y <= std::min(nb - 1, by + 1); ++y)
                  for (std::int32_t x = std::max(0, bx - 1); x <= std::min(nb - 1, bx + 1); ++x)
                    summary[static_cast<std::size_t>(x + nb * (y + nb * z))].changed = ~std::uint64_t(0);
            }
            if (profile) {
              std::uint64_t busy1 = 0;
              workers.combine_each([&](const Worker& x) { busy1 += x.block_cycles; });
              const std::uint64_t span = static_cast<std::uint64_t>(lanes) * (__rdtsc() - ph0);
              idle_cycles += span > busy1 - busy0 ? span - (busy1 - busy0) : 0;
            }
            accepted += total(kAccepted) - before;
          }
          if (opt.progress)
            opt.progress(std::min(0.99, static_cast<double>(total(kAccepted)) / static_cast<double>(s.pts.size() + 1)));
        }
        ++st.passes;
        st.blocks_visited += visited, st.blocks_quiet += quiet;
        for (int k = 0; k < kOutcomes; ++k) attempts += total(k);
        st.attempts_per_pass.push_back(attempts);
        if (profile)
          std::fprintf(stderr, "  pass %d: blocks of %d voxels, sweep %d: %lld accepted of %lld attempts, %.2f s (%lld blocks visited, %lld quiet)\n",
                       st.passes, block, sweep, static_cast<long long>(accepted), static_cast<long long>(attempts), wall() - pass_start, static_cast<long long>(visited),
                       static_cast<long long>(quiet));
        pass_start = wall();
        if (accepted == 0) break;
      }
      if (whole) break;
    }
    const std::uint64_t c4 = __rdtsc();
    const double w4 = wall();
    // Time-stamp counter ticks per second, to turn the per-attempt counts into seconds.
    const double tsc = static_cast<double>(c4 - c0) / std::max(1e-9, w4 - w0);
    auto sec = [&](std::uint64_t c) { return static_cast<double>(c) / tsc; };
    st.seconds = {{"setup_fidelity", sec(c1 - c0)}, {"setup_leaves", sec(c2 - c1)}, {"setup_outer", sec(c3 - c2)},
                  {"collapses", sec(c4 - c3)}};
    // Points: lattice position, hint, failed entry, dead, changed, tried, deferred, reach; tetrahedra: vertices, label, alive.
    const std::size_t point_bytes = s.pts.size() * (sizeof(L3) + 4 + 4 + 1 + 8 + 8 + 1 + 1);
    const std::size_t tet_bytes = s.tets.size() * (sizeof(s.tets[0]) + 4 + 1);
    st.bytes = static_cast<std::int64_t>(point_bytes + tet_bytes + s.inc.bytes() + fidelity.bytes() + leaves.bytes() + outer.bytes());
    {
      static const char* outcome[] = {"accepted", "rejected_quality", "rejected_stratum", "rejected_link", "rejected_embedding",
                                      "rejected_mesh_to_image", "rejected_image_to_mesh", "rejected_manifold", "rejected_edge_length",
                                      "deferred"};
      static const char* step[] = {"quality", "stratum", "star_b", "tet_link", "boundary_links", "mesh_to_image",
                                   "image_to_mesh", "single_manifold", "no_fold", "outer_clash", "commit"};
      for (int k = 0; k < kOutcomes; ++k) {
        std::uint64_t cy = 0;
        workers.combine_each([&](const Worker& x) { cy += x.cycles[static_cast<std::size_t>(k)]; });
        st.seconds_by_outcome.emplace_back(outcome[k], sec(cy));
      }
      for (int k = 0; k < 11; ++k) {
        std::uint64_t cy = 0;
        workers.combine_each([&](const Worker& x) { cy += x.step[static_cast<std::size_t>(k)]; });
        st.seconds_by_step.emplace_back(step[k], sec(cy));
      }
    }
    st.attempts = 0;
    for (int k = 0; k < kOutcomes; ++k)
      if (k != kDeferred) st.attempts += total(k);
    st.accepted = total(kAccepted);
    st.rejected_quality = total(kQuality);
    st.rejected_stratum = total(kStratum);
    st.rejected_link = total(kLink);
    st.rejected_embedding = total(kEmbedding);
    st.rejected_mesh_to_image = total(kMeshToImage);
    st.rejected_image_to_mesh = total(kImageToMesh);
    st.rejected_manifold = total(kManifold);
    st.rejected_edge_length = total(kEdgeLength);
    st.deferred = total(kDeferred);
    workers.combine_each([&](const Worker& x) { st.repeats_skipped += x.repeats; });
    if (std::getenv("HORD_PROFILE")) {
      auto mb = [](std::size_t b) { return static_cast<double>(b) / 1048576.0; };
      std::fprintf(stderr, "  bytes: points %.0f tets %.0f incidence %.0f fidelity %.0f (%zu entries) leaves %.0f outer %.0f MB\n",
                   mb(point_bytes), mb(tet_bytes),
                   mb(s.inc.bytes()), mb(fidelity.bytes()), fidelity.entries(), mb(leaves.bytes()), mb(outer.bytes()));
      std::fprintf(stderr, "  repeats skipped: %lld edges popped again right after themselves\n", static_cast<long long>(st.repeats_skipped));
      auto g = [](std::uint64_t c) { return static_cast<double>(c) * 1e-9; };
      std::fprintf(stderr, "  setup: fidelity %.2f leaves %.2f outer %.2f Gcycles; loop %.2f Gcycles\n", g(c1 - c0), g(c2 - c1),
                   g(c3 - c2), g(c4 - c3));
      std::fprintf(stderr, "  phases: %lld blocks visited, %lld quiet ones passed over; %.2f thread Gcycles idle (%d threads)\n",
                   static_cast<long long>(st.blocks_visited), static_cast<long long>(st.blocks_quiet), g(idle_cycles), lanes);
      std::uint64_t blocks = 0, firsts = 0, sorts = 0, items = 0, pushes = 0, attempts = 0;
      workers.combine_each([&](const Worker& x) {
        blocks += x.block_cycles, firsts += x.first_cycles, sorts += x.sort_cycles, items += x.first_items, pushes += x.push_cycles;
        for (auto c : x.cycles) attempts += c;
      });
      std::fprintf(stderr,
                   "  blocks %.2f thread Gcycles: first push %.2f (%llu edges, their sort %.2f), attempts %.2f, pushes after "
                   "collapses %.2f, pops, edge checks and timers %.2f\n",
                   g(blocks), g(firsts), static_cast<unsigned long long>(items), g(sorts), g(attempts), g(pushes),
                   g(blocks) - g(firsts) - g(attempts) - g(pushes));
      static const char* names[] = {"accepted", "quality", "stratum", "link", "embedding", "h(M,I)", "h(I,M)", "manifold", "edge len", "deferred"};
      for (int k = 0; k < kOutcomes; ++k) {
        std::uint64_t cy = 0;
        workers.combine_each([&](const Worker& x) { cy += x.cycles[static_cast<std::size_t>(k)]; });
        const auto n = total(k);
        std::fprintf(stderr, "  %-9s %10lld attempts %8.2f Gcycles %8.0f cycles each\n", names[k], static_cast<long long>(n),
                     g(cy), n ? static_cast<double>(cy) / static_cast<double>(n) : 0.0);
      }
      static const char* steps[] = {"quality", "stratum", "star b", "tet link", "boundary links", "h(M,I)", "h(I,M)",
                                    "manifold", "no fold", "clash", "commit"};
      for (int k = 0; k < 11; ++k) {
        std::uint64_t cy = 0;
        workers.combine_each([&](const Worker& x) { cy += x.step[static_cast<std::size_t>(k)]; });
        std::int64_t n = 0;
        workers.combine_each([&](const Worker& x) { n += x.reached[static_cast<std::size_t>(k)]; });
        std::fprintf(stderr, "    step %-15s %8.2f Gcycles %10lld passed %8.0f cycles each\n", steps[k], g(cy), static_cast<long long>(n),
                     n ? static_cast<double>(cy) / static_cast<double>(n) : 0.0);
      }
    }
  }

  std::int64_t total(int k) {
    std::int64_t n = 0;
    workers.combine_each([&](const Worker& x) { n += x.count[static_cast<std::size_t>(k)]; });
    return n;
  }

  void compact(fill::LatticeTets& m) const {
    fill::LatticeTets out;
    compact_cells(s.pts, s.tets, s.alive, s.lab, out.points, out.tets, out.labels);
    m = std::move(out);
  }
};

}  // namespace

Stats decimate(fill::LatticeTets& mesh, const Input& input, const Options& options) {
  Decimator d(mesh, input, options);
  d.run();
  d.compact(mesh);
  return d.st;
}

}  // namespace hord::decimate
