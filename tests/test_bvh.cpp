// The bounding-volume hierarchy and the mesh targets of the distance engine:
// built in parallel, they must equal the one-thread build exactly (the
// mesher's output may not depend on the thread count), and answer queries
// like brute force.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <random>

#include "check/distance_engine.hpp"
#include "geometry/bvh.hpp"

namespace hord {
namespace {

using geom::Bvh;
using geom::P;

struct Boxes {
  std::vector<P<3>> lo, hi;
};

Boxes random_boxes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(0.0, 100.0), ext(0.0, 2.0);
  Boxes b;
  for (std::size_t i = 0; i < n; ++i) {
    P<3> l{}, h{};
    for (int a = 0; a < 3; ++a) {
      // Coarse positions: many equal centres, which the median split must order.
      l[a] = std::floor(pos(rng));
      h[a] = l[a] + std::floor(ext(rng));
    }
    b.lo.push_back(l);
    b.hi.push_back(h);
  }
  return b;
}

Bvh<3> build_with(int threads, const Boxes& b) {
  Bvh<3> t;
  tbb::task_arena arena(threads);
  arena.execute([&] { t.build(b.lo, b.hi); });
  return t;
}

// The node count by the definition (one leaf up to kLeafSize, else two halves).
std::int32_t count_by_definition(std::int32_t n) {
  if (n <= 0) return 0;
  if (n <= Bvh<3>::kLeafSize) return 1;
  return 1 + count_by_definition(n / 2) + count_by_definition(n - n / 2);
}

TEST(Bvh, NodeCountMatchesTheRecursiveDefinition) {
  for (std::int32_t n = 0; n <= 3000; ++n) ASSERT_EQ(Bvh<3>::node_count(n), count_by_definition(n)) << n;
  for (std::int32_t n : {65535, 65536, 65537, 1000001}) EXPECT_EQ(Bvh<3>::node_count(n), count_by_definition(n)) << n;
}

TEST(Bvh, ParallelBuildEqualsTheOneThreadBuild) {
  const Boxes b = random_boxes(100000, 7);
  const Bvh<3> one = build_with(1, b), two = build_with(2, b);
  ASSERT_EQ(one.nodes.size(), static_cast<std::size_t>(Bvh<3>::node_count(100000)));
  ASSERT_EQ(one.nodes.size(), two.nodes.size());
  EXPECT_EQ(one.order, two.order);
  for (std::size_t k = 0; k < one.nodes.size(); ++k) {
    const auto &x = one.nodes[k], &y = two.nodes[k];
    ASSERT_TRUE(x.lo == y.lo && x.hi == y.hi && x.left == y.left && x.right == y.right && x.begin == y.begin && x.end == y.end) << k;
  }
  // Every primitive in exactly one leaf, inside its leaf's box.
  std::vector<int> seen(100000, 0);
  for (const auto& nd : one.nodes) {
    if (nd.left >= 0) continue;
    for (std::int32_t k = nd.begin; k < nd.end; ++k) {
      const auto i = static_cast<std::size_t>(one.order[static_cast<std::size_t>(k)]);
      ++seen[i];
      for (int a = 0; a < 3; ++a) EXPECT_TRUE(nd.lo[a] <= b.lo[i][a] && b.hi[i][a] <= nd.hi[a]);
    }
  }
  for (int s : seen) ASSERT_EQ(s, 1);
  // Leaves list their ids ascending; every node's box is the tight box of the
  // primitives below it (inner boxes are made from the children's).
  std::vector<std::array<double, 6>> tight(one.nodes.size());
  for (std::size_t k = one.nodes.size(); k-- > 0;) {
    const auto& nd = one.nodes[k];
    auto& t = tight[k];
    t = {1e300, 1e300, 1e300, -1e300, -1e300, -1e300};
    auto add = [&](const std::array<double, 6>& u) {
      for (int a = 0; a < 3; ++a) t[a] = std::min(t[a], u[a]), t[3 + a] = std::max(t[3 + a], u[3 + a]);
    };
    if (nd.left >= 0) {
      add(tight[static_cast<std::size_t>(nd.left)]), add(tight[static_cast<std::size_t>(nd.right)]);
    } else {
      for (std::int32_t j = nd.begin; j < nd.end; ++j) {
        const auto i = static_cast<std::size_t>(one.order[static_cast<std::size_t>(j)]);
        if (j > nd.begin) {
          ASSERT_LT(one.order[static_cast<std::size_t>(j) - 1], one.order[static_cast<std::size_t>(j)]);
        }
        add({b.lo[i][0], b.lo[i][1], b.lo[i][2], b.hi[i][0], b.hi[i][1], b.hi[i][2]});
      }
    }
    for (int a = 0; a < 3; ++a) ASSERT_TRUE(nd.lo[a] == t[a] && nd.hi[a] == t[3 + a]) << k;
  }
}

TEST(Bvh, NearestAndOverlapAgreeWithBruteForce) {
  const Boxes b = random_boxes(50000, 11);
  const Bvh<3> t = build_with(2, b);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pos(-5.0, 105.0);
  for (int q = 0; q < 300; ++q) {
    const P<3> p{pos(rng), pos(rng), pos(rng)};
    auto d2 = [&](std::int32_t i) { return geom::point_aabb_dist2<3>(p, b.lo[static_cast<std::size_t>(i)], b.hi[static_cast<std::size_t>(i)]); };
    double best = std::numeric_limits<double>::infinity();
    for (std::int32_t i = 0; i < 50000; ++i) best = std::min(best, d2(i));
    EXPECT_EQ(t.nearest(p, d2).first, best);
    const P<3> lo{p[0] - 3, p[1] - 3, p[2] - 3}, hi{p[0] + 3, p[1] + 3, p[2] + 3};
    auto hits = [&](std::size_t i) {
      bool hit = true;
      for (int a = 0; a < 3; ++a) hit &= !(b.hi[i][a] < lo[a] || b.lo[i][a] > hi[a]);
      return hit;
    };
    // any_within: is some box within r? (and it stops early: not observable here)
    for (double r : {0.0, 0.5, 1.0, 2.0, 4.0}) {
      int calls = 0;
      const bool any = t.any_within(p, [&](std::int32_t i) { ++calls; return d2(i); }, [&](double x2) { return x2 <= r * r; });
      EXPECT_EQ(any, best <= r * r) << q << " " << r;
      EXPECT_LE(calls, 50000);
    }
    // Candidates: every overlapping box once, plus some others of their leaves.
    std::vector<int> found(50000, 0);
    t.overlapping(lo, hi, [&](std::int32_t i) { ++found[static_cast<std::size_t>(i)]; });
    for (std::size_t i = 0; i < 50000; ++i) {
      ASSERT_LE(found[i], 1);
      if (hits(i)) {
        ASSERT_EQ(found[i], 1) << i;
      }
    }
  }
}

// A lattice terrain of unit squares over n x n cells, two triangles each, at
// integer heights: the facets, their points and their lattice points.
struct Terrain {
  std::vector<Vec<3>> pts;
  std::vector<std::array<std::int64_t, 3>> ipts;
  std::vector<detail::MeshFacet<3>> facets;
  std::vector<std::int32_t> ids;
};
template <class Height>
Terrain terrain(int n, Height height) {
  Terrain t;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) {
      t.pts.push_back({double(x), double(y), double(height(x, y))});
      t.ipts.push_back({x, y, height(x, y)});
    }
  auto id = [&](int x, int y) { return static_cast<std::int32_t>(x + (n + 1) * y); };
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      t.facets.push_back({1, 0, {id(x, y), id(x + 1, y), id(x + 1, y + 1)}});
      t.facets.push_back({1, 0, {id(x, y), id(x + 1, y + 1), id(x, y + 1)}});
    }
  for (std::size_t k = 0; k < t.facets.size(); ++k) t.ids.push_back(static_cast<std::int32_t>(k));
  return t;
}

// A lattice terrain of unit squares, two triangles each, over n x n cells:
// every interior diagonal and every flat interior edge has a coplanar
// neighbour forming a convex quad (partners), except across the folds.
TEST(FacetTargets, ParallelPartnersEqualTheOneThreadOnesAndPairCoplanarConvexNeighbours) {
  const int n = 60;
  auto height = [](int x, int y) { return (x / 7 + y / 5) % 3; };  // flat patches with folds between
  const Terrain t = terrain(n, height);
  detail::engine::FacetTargets<3> one, two;
  tbb::task_arena(1).execute([&] { one.build(t.facets, t.ids, t.pts, t.ipts, 0.0); });
  tbb::task_arena(2).execute([&] { two.build(t.facets, t.ids, t.pts, t.ipts, 0.0); });
  EXPECT_EQ(one.partners, two.partners);
  // The two triangles of a flat cell are partners of each other.
  std::size_t flat = 0, paired = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const bool is_flat = height(x, y) == height(x + 1, y) && height(x, y) == height(x, y + 1) && height(x, y) == height(x + 1, y + 1);
      const std::size_t a = static_cast<std::size_t>(2 * (x + n * y)), b = a + 1;
      const auto& pa = one.partners[a];
      const bool has = std::find(pa.begin(), pa.end(), static_cast<std::int32_t>(b)) != pa.end();
      flat += is_flat, paired += has;
      if (is_flat) {
        EXPECT_TRUE(has) << x << " " << y;
      }
    }
  EXPECT_GT(flat, 1000u);
  // Across folds the diagonal's triangles are not coplanar: fewer pairs than cells.
  EXPECT_LT(paired, static_cast<std::size_t>(n * n));
}

// The covering radius (largest distance from a point of a piece to its
// nearest corner), used to certify a piece from its corners' distances, must
// bound that distance everywhere and be attained: compared with a dense
// sampling of random triangles (acute, right, obtuse, nearly flat),
// rectangles and segments.
TEST(CertifyPiece, CoveringRadiusBoundsTheDistanceToTheNearestCorner) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coord(-4, 4);
  auto nearest_corner = [](const auto& corners, const P<3>& x) {
    double best = 1e300;
    for (const auto& c : corners) best = std::min(best, std::sqrt(geom::dist2<3>(c, x)));
    return best;
  };
  int obtuse = 0, acute = 0;
  for (int k = 0; k < 400; ++k) {
    detail::engine::SimplexPiece<3> t;
    for (auto& v : t.c)
      for (auto& x : v) x = coord(rng);
    if (k % 50 == 0) t.c[2] = {0.5 * (t.c[0][0] + t.c[1][0]) + 1e-3, 0.5 * (t.c[0][1] + t.c[1][1]), 0.5 * (t.c[0][2] + t.c[1][2])};
    if (k % 50 == 1) t.c = {P<3>{0, 0, 0}, P<3>{3, 0, 0}, P<3>{0, 4, 0}};  // right angle: half the hypotenuse
    const double rho = t.covering_radius();
    double worst = 0;
    constexpr int n = 120;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        const double u = double(i) / n, v = double(j) / n, w = 1 - u - v;
        P<3> x{};
        for (int a = 0; a < 3; ++a) x[a] = w * t.c[0][a] + u * t.c[1][a] + v * t.c[2][a];
        worst = std::max(worst, nearest_corner(t.c, x));
      }
    EXPECT_LE(worst, rho + 1e-12) << k;
    const double a2 = geom::dist2<3>(t.c[1], t.c[2]), b2 = geom::dist2<3>(t.c[2], t.c[0]), e2 = geom::dist2<3>(t.c[0], t.c[1]);
    const double m2 = std::max({a2, b2, e2});
    if (2 * m2 > a2 + b2 + e2) {
      ++obtuse;  // a bound there (half the longest side), not always attained
    } else {
      ++acute;
      EXPECT_GE(worst, rho * (1 - 0.02)) << k;  // attained at the circumcentre, inside
    }
    if (k % 50 == 1) {
      EXPECT_DOUBLE_EQ(rho, 2.5);
    }
  }
  EXPECT_GT(obtuse, 50);
  EXPECT_GT(acute, 50);
  // A rectangle: half its diagonal, attained at the centre.
  const auto r = detail::engine::BoxPiece<3>::from(geom::BoxFace<3>{2, 1.0, {0, 0, 1}, {3, 4, 1}});
  EXPECT_DOUBLE_EQ(r.covering_radius(), 2.5);
  EXPECT_DOUBLE_EQ(nearest_corner(r.c, r.centre()), 2.5);
  // A segment (2D): half its length.
  detail::engine::SimplexPiece<2> seg;
  seg.c = {P<2>{1, 1}, P<2>{4, 5}};
  EXPECT_DOUBLE_EQ(seg.covering_radius(), 2.5);
}

// The engine's certify_piece skips the nearest search when some target is
// near enough for the centre test, and reuses the nearest targets of corners
// it probed before. Its decisions must be those of the plain procedure (the
// nearest of every centre and corner searched afresh), written out here as
// the oracle (certify_piece before those two shortcuts).
template <class Piece, class Targets>
bool plain_certify(const Piece& piece, const Targets& targets, double bound, double tol) {
  using namespace detail::engine;
  std::vector<std::pair<Piece, int>> stack{{piece, 0}};
  while (!stack.empty()) {
    auto [p, depth] = stack.back();
    stack.pop_back();
    const P<3> m = p.centre();
    const double rad = radius<3>(p.c, m);
    const auto [d2, id] = targets.nearest(m);
    const double d = std::sqrt(d2);
    if (d > bound) return false;
    double u = std::min(targets.upper(p.c, id), d + rad);
    if (u > bound) {
      double far = 0;
      for (const auto& c : p.c) {
        const auto [cd2, cid] = targets.nearest(c);
        const double cd = std::sqrt(cd2);
        if (cd > bound) return false;
        far = std::max(far, cd);
        u = std::min(u, targets.upper(p.c, cid));
      }
      u = std::min(u, far + p.covering_radius());
    }
    if (u <= bound) continue;
    if (rad <= 0.5 * tol || depth >= kMaxDepth) return false;
    p.split([&, next = depth + 1](const Piece& q) { stack.emplace_back(q, next); });
  }
  return true;
}

TEST(CertifyPiece, DecidesLikeThePlainProcedure) {
  // A wavy terrain of triangles (the targets) and random triangles and
  // rectangles above it, at bounds around their distances.
  const Terrain ground = terrain(40, [](int x, int y) { return ((x * 7 + y * 3) % 5) / 2; });
  detail::engine::FacetTargets<3> targets;
  targets.build(ground.facets, ground.ids, ground.pts, ground.ipts, 0.0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> xy(2, 38), z(0, 4), side(0.5, 6), bound(0.6, 2.5);
  int yes = 0, no = 0;
  std::vector<std::pair<detail::engine::SimplexPiece<3>, int>> tstack;
  std::vector<std::pair<detail::engine::BoxPiece<3>, int>> bstack;
  for (int k = 0; k < 1500; ++k) {
    const double b = bound(rng);
    detail::engine::SimplexPiece<3> t;
    const P<3> o{xy(rng), xy(rng), z(rng)};
    for (auto& v : t.c) v = {o[0] + side(rng), o[1] + side(rng), o[2] + z(rng) - 2};
    const bool got = detail::engine::certify_piece<3>(t, targets, b, 1e-3, tstack);
    ASSERT_EQ(got, plain_certify(t, targets, b, 1e-3)) << k;
    (got ? yes : no)++;
    const double w = side(rng), h = side(rng);
    const auto r = detail::engine::BoxPiece<3>::from(geom::BoxFace<3>{2, o[2], {o[0], o[1], o[2]}, {o[0] + w, o[1] + h, o[2]}});
    const bool got_box = detail::engine::certify_piece<3>(r, targets, b, 1e-3, bstack);
    ASSERT_EQ(got_box, plain_certify(r, targets, b, 1e-3)) << k;
    (got_box ? yes : no)++;
  }
  EXPECT_GT(yes, 300);
  EXPECT_GT(no, 300);
}

// A hint (a face that certified a piece before) is tested before the search
// at every piece of certify_piece: it must never change an answer, whatever
// it holds (the last face found, a random face, one out of range), and what
// it is set to must be a face. Voxel faces of a lumpy blob, random triangles
// and rectangles near them, at bounds around their distances.
TEST(CertifyPiece, AHintNeverChangesTheAnswer) {
  const int n = 24;
  auto inside = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= n || y >= n || z >= n) return false;
    const double dx = x - 11.5, dy = y - 11.5, dz = z - 11.5;
    return dx * dx + dy * dy + dz * dz < 64 + 12 * std::sin(x * 0.9) * std::cos(y * 0.7) + ((x * 7 + y * 3 + z) % 5 == 0 ? 9 : 0);
  };
  std::vector<detail::ImageFace<3>> faces;
  for (int z = 0; z <= n; ++z)
    for (int y = 0; y <= n; ++y)
      for (int x = 0; x <= n; ++x)
        for (int a = 0; a < 3; ++a) {
          int q[3] = {x, y, z};
          --q[a];
          const bool hi = inside(x, y, z), lo = inside(q[0], q[1], q[2]);
          if (hi != lo) faces.push_back({static_cast<Label>(lo), static_cast<Label>(hi), a, {x, y, z}});
        }
  std::vector<std::int32_t> ids(faces.size());
  for (std::size_t k = 0; k < ids.size(); ++k) ids[k] = static_cast<std::int32_t>(k);
  detail::engine::FaceTargets<3> targets;
  targets.build(faces, ids, {n, n, n}, {1.0, 1.0, 1.0});
  ASSERT_GT(targets.size(), 1000u);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> at(0, n), off(-3, 3), bound(0.6, 2.5);
  std::uniform_int_distribution<int> pick(-5, static_cast<int>(targets.size()) + 5);
  std::vector<std::pair<detail::engine::SimplexPiece<3>, int>> tstack;
  std::vector<std::pair<detail::engine::BoxPiece<3>, int>> bstack;
  int yes = 0, no = 0, hinted = 0;
  std::int32_t last = -1, last_box = -1;
  for (int k = 0; k < 3000; ++k) {
    const double b = bound(rng);
    // Near the surface: start from a face's centre.
    const auto r0 = targets.rect_of(static_cast<std::size_t>(std::uniform_int_distribution<std::size_t>(0, targets.size() - 1)(rng)));
    const P<3> o{0.5 * (r0.lo[0] + r0.hi[0]), 0.5 * (r0.lo[1] + r0.hi[1]), 0.5 * (r0.lo[2] + r0.hi[2])};
    detail::engine::SimplexPiece<3> t;
    for (auto& v : t.c) v = {o[0] + off(rng), o[1] + off(rng), o[2] + off(rng)};
    const bool plain = detail::engine::certify_piece<3>(t, targets, b, 1e-3, tstack);
    std::int32_t random_hint = pick(rng);
    const std::int32_t before = last;
    const bool with_last = detail::engine::certify_piece<3>(t, targets, b, 1e-3, tstack, &last);
    const bool with_random = detail::engine::certify_piece<3>(t, targets, b, 1e-3, tstack, &random_hint);
    ASSERT_EQ(with_last, plain) << k;
    ASSERT_EQ(with_random, plain) << k;
    ASSERT_TRUE(last == -1 || (last >= 0 && static_cast<std::size_t>(last) < targets.size())) << k;
    ASSERT_TRUE(random_hint == -1 || (random_hint >= 0 && static_cast<std::size_t>(random_hint) < targets.size())) << k;
    hinted += before >= 0 && before == last && plain;
    (plain ? yes : no)++;
    const double w = std::abs(off(rng)) + 0.2, h = std::abs(off(rng)) + 0.2;
    const auto r = detail::engine::BoxPiece<3>::from(geom::BoxFace<3>{2, o[2], {o[0], o[1], o[2]}, {o[0] + w, o[1] + h, o[2]}});
    const bool plain_box = detail::engine::certify_piece<3>(r, targets, b, 1e-3, bstack);
    ASSERT_EQ(detail::engine::certify_piece<3>(r, targets, b, 1e-3, bstack, &last_box), plain_box) << k;
  }
  EXPECT_GT(yes, 500);
  EXPECT_GT(no, 500);
  EXPECT_GT(hinted, 0);  // the hint was used and kept
}

// violations over a subset (by index, as the refinement's incremental
// fidelity rounds ask) flags what it flags for a copy of those pieces.
TEST(Violations, ASubsetByIndexAnswersAsItsCopy) {
  const Terrain ground = terrain(30, [](int x, int y) { return ((x * 5 + y * 2) % 4) / 2; });
  detail::engine::FacetTargets<3> targets;
  targets.build(ground.facets, ground.ids, ground.pts, ground.ipts, 0.0);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> xy(2, 28), z(0, 3), side(0.5, 4);
  std::vector<detail::engine::BoxPiece<3>> all;
  for (int k = 0; k < 800; ++k) {
    const P<3> o{xy(rng), xy(rng), z(rng)};
    all.push_back(detail::engine::BoxPiece<3>::from(geom::BoxFace<3>{2, o[2], {o[0], o[1], o[2]}, {o[0] + side(rng), o[1] + side(rng), o[2]}}));
  }
  std::vector<std::uint32_t> subset;
  std::vector<detail::engine::BoxPiece<3>> copy;
  for (std::uint32_t k = 0; k < all.size(); ++k)
    if (rng() % 3 == 0) subset.push_back(k), copy.push_back(all[k]);
  const double bound = 1.5;
  const auto whole = detail::engine::violations<3>(all, targets, bound, 1e-3);
  const auto by_index = detail::engine::violations<3>(all, targets, bound, 1e-3, &subset);
  const auto of_copy = detail::engine::violations<3>(copy, targets, bound, 1e-3);
  ASSERT_EQ(by_index.size(), subset.size());
  EXPECT_EQ(by_index, of_copy);
  int bad = 0;
  for (std::size_t q = 0; q < subset.size(); ++q) {
    EXPECT_EQ(by_index[q], whole[subset[q]]) << q;
    bad += by_index[q];
  }
  EXPECT_GT(bad, 10);
  EXPECT_LT(bad, static_cast<int>(subset.size()) - 10);
}

}  // namespace
}  // namespace hord
