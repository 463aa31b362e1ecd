// The refinement loop checks each leaf's own conditions incrementally (only
// leaves whose neighbourhood changed) and then builds the surface from a full
// analysis of the minimal edges and faces without repeating them. Here the
// converged tree gets the full analysis with every leaf's conditions: it must
// find nothing to split, on phantoms and on random images, at several bounds.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "hord/iso_grid.hpp"
#include "hord/phantom.hpp"
#include "hord/surface.hpp"
#include "support/random_images.hpp"
#include "octree/linear_tree.hpp"
#include "surface/analysis.hpp"
#include "surface/refine.hpp"

using namespace hord;

namespace {

// Refines `im` at bound h, then analyses the final tree with and without the
// leaf conditions.
void expect_incremental_complete(const Image3& im, double h, const std::string& what) {
  const IsoGrid<3> iso = make_iso_grid(im);
  SurfaceOptions so;
  so.h_im = so.h_mi = h;
  const surface::RefineOptions ro = surface::refine_options(so, iso);
  const surface::Refined rf = surface::refine(iso, ro);
  const octree::LabelPyramid<3> pyramid(rf.rooted, rf.tree.root_level);
  const surface::Analysis full = surface::analyse(rf.tree, rf.rooted, pyramid, true);
  EXPECT_EQ(full.splits(), 0u) << what << " h=" << h << ": manifold " << full.reasons.manifold << ", local topology "
                               << full.reasons.interface_disk << ", cycle " << full.reasons.cycle;
  // The surface's analysis is the full one minus the leaf conditions.
  const surface::Analysis edges_faces = surface::analyse(rf.tree, rf.rooted, pyramid, false);
  ASSERT_EQ(edges_faces.faces.size(), full.faces.size());
  ASSERT_EQ(edges_faces.edges.size(), full.edges.size());
  for (std::size_t k = 0; k < full.faces.size(); ++k) ASSERT_EQ(edges_faces.face_info[k].piece, full.face_info[k].piece) << what;
}

Image3 random_bumps(unsigned seed, int n, int materials) {
  std::mt19937 rng(seed);
  return test::random_balls(rng, n, materials, 7, 1.5);
}

// The 3D phantoms at `size`, then `trials` random images of `random_size`
// (seeds from `seed`, two to four materials), with their names.
std::vector<std::pair<Image3, std::string>> phantoms_and_random(int size, unsigned seed, unsigned trials, int random_size) {
  std::vector<std::pair<Image3, std::string>> images;
  for (const auto& p : phantom_catalogue()) {
    if (p.dim != 3) continue;
    auto im = make_phantom(p.name, size);
    EXPECT_TRUE(im.ok()) << p.name;
    if (im.ok()) images.emplace_back(std::get<Image3>(im.value()), p.name);
  }
  for (unsigned trial = 0; trial < trials; ++trial)
    images.emplace_back(random_bumps(seed + trial, random_size, 2 + static_cast<int>(trial % 3)), "random " + std::to_string(trial));
  return images;
}

}  // namespace

TEST(RefineAnalysis, IncrementalLeafConditionsLeaveNothingForTheFullAnalysis) {
  for (const auto& p : phantom_catalogue()) {
    if (p.dim != 3) continue;
    auto im = make_phantom(p.name, 28);
    ASSERT_TRUE(im.ok());
    for (double h : {0.0, 1.0, 3.0}) expect_incremental_complete(std::get<Image3>(im.value()), h, p.name);
  }
}

TEST(RefineAnalysis, IncrementalLeafConditionsLeaveNothingForTheFullAnalysisOnRandomImages) {
  for (unsigned trial = 0; trial < 12; ++trial)
    for (double h : {1.0, 2.0})
      expect_incremental_complete(random_bumps(100 + trial, 24, 2 + static_cast<int>(trial % 3)), h, "random " + std::to_string(trial));
}

// Fidelity rounds after the first check only what changed (FidelityMemo): the
// refinement must reach the same tree as when every round checks everything.
TEST(RefineFidelity, IncrementalRoundsReachTheTreeOfFullRounds) {
  const auto images = phantoms_and_random(28, 300, 8, 24);
  int with_later_rounds = 0;
  for (const auto& [im, name] : images)
    for (double h : {0.5, 1.0, 2.0}) {
      const IsoGrid<3> iso = make_iso_grid(im);
      SurfaceOptions so;
      so.h_im = so.h_mi = h;
      surface::RefineOptions ro = surface::refine_options(so, iso);
      const surface::Refined inc = surface::refine(iso, ro);
      ro.incremental_fidelity = false;
      const surface::Refined full = surface::refine(iso, ro);
      EXPECT_EQ(inc.tree.keys, full.tree.keys) << name << " h=" << h;
      EXPECT_EQ(inc.tree.levels, full.tree.levels) << name << " h=" << h;
      EXPECT_EQ(inc.stats.fidelity_splits, full.stats.fidelity_splits) << name << " h=" << h;
      with_later_rounds += inc.stats.fidelity_splits > 0;
    }
  // Most cases need a fidelity split, so a second fidelity round runs on a memo.
  EXPECT_GT(with_later_rounds, 10);
}

// Freeing the analysis's edges before the surface (so that a later round
// analyses in full instead of updating) changes no tree: freed after every
// fidelity round, and never, as by default.
TEST(RefineFidelity, FreedEdgesReachTheSameTree) {
  const auto images = phantoms_and_random(28, 300, 8, 24);
  int with_later_rounds = 0;
  for (const auto& [im, name] : images)
    for (double h : {0.5, 1.0}) {
      const IsoGrid<3> iso = make_iso_grid(im);
      SurfaceOptions so;
      so.h_im = so.h_mi = h;
      surface::RefineOptions ro = surface::refine_options(so, iso);
      const surface::Refined by_default = surface::refine(iso, ro);
      ro.release_edges_below = 1.0;
      const surface::Refined always = surface::refine(iso, ro);
      ro.release_edges_below = 0.0;
      const surface::Refined never = surface::refine(iso, ro);
      EXPECT_EQ(always.tree.keys, by_default.tree.keys) << name << " h=" << h;
      EXPECT_EQ(always.tree.levels, by_default.tree.levels) << name << " h=" << h;
      EXPECT_EQ(never.tree.keys, by_default.tree.keys) << name << " h=" << h;
      EXPECT_EQ(never.tree.levels, by_default.tree.levels) << name << " h=" << h;
      EXPECT_EQ(always.surface.tris.size(), by_default.surface.tris.size()) << name << " h=" << h;
      with_later_rounds += always.stats.fidelity_splits > 0;
    }
  // Most cases split for fidelity, so a round after freed edges runs.
  EXPECT_GT(with_later_rounds, 10);
}

// The per-leaf flags of the voxel-only conditions survive a split only on the
// leaves that are still the same cubes; the children of a split leaf (the
// first of which has its parent's key) start without.
TEST(RefineAnalysis, VoxelFlagsFollowTheUnchangedLeaves) {
  octree::LinearTree<3> before = octree::make_root<3>(3);
  before = octree::split_leaves(before, std::vector<char>(1, 1));  // 8 leaves of size 4
  std::vector<char> flags(before.size(), 1);
  flags[5] = 0;
  std::vector<char> split(before.size(), 0);
  split[0] = split[3] = 1;
  const octree::LinearTree<3> after = octree::split_leaves(before, split);
  ASSERT_EQ(after.size(), 22u);
  const std::vector<char> carried = surface::carry_voxel_flags(before, flags, after);
  ASSERT_EQ(carried.size(), after.size());
  int kept = 0;
  for (std::size_t i = 0; i < after.size(); ++i) {
    const bool old_leaf = after.levels[i] == 2;
    if (!old_leaf) {
      EXPECT_EQ(carried[i], 0) << i;
      continue;
    }
    // The same cube in `before`, and its flag.
    std::size_t j = 0;
    while (before.keys[j] != after.keys[i]) ++j;
    EXPECT_EQ(carried[i], flags[j]) << i;
    kept += carried[i];
  }
  EXPECT_EQ(kept, 5);  // 8 leaves, two split, one without its flag
}

// Labels carried over a refinement are those the pyramid gives every leaf
// of the refined tree: on a random image, after splits at random and the
// balance they force, several times over.
TEST(RefineAnalysis, CarriedLabelsAreThePyramids) {
  std::mt19937 rng(4);
  Image3 im;
  im.dims = {19, 17, 23};
  im.labels.resize(static_cast<std::size_t>(im.dims[0] * im.dims[1] * im.dims[2]));
  std::uniform_int_distribution<int> pick(0, 3);
  for (auto& l : im.labels) l = static_cast<Label>(pick(rng));
  const IsoGrid<3> iso = make_iso_grid(im);
  int root_level = 0;
  const octree::RootedGrid<3> rooted = surface::place_root(iso, 0, 2.0, &root_level);
  const octree::LabelPyramid<3> pyramid(rooted, root_level);
  octree::LinearTree<3> tree = octree::make_root<3>(root_level);
  std::vector<octree::LabelSet> ls{pyramid.query(tree.anchor(0), tree.levels[0])};
  std::size_t kept_total = 0;
  for (int round = 0; round < 5; ++round) {
    std::vector<char> split(tree.size(), 0);
    for (auto& c : split) c = round < 2 || std::uniform_int_distribution<int>(0, 3)(rng) == 0;
    std::vector<char> fresh;
    for (std::size_t i = 0; i < tree.size(); ++i) fresh.insert(fresh.end(), split[i] && tree.levels[i] > 0 ? 8 : 1, split[i] && tree.levels[i] > 0);
    const octree::LinearTree<3> before = tree;
    tree = octree::split_leaves(tree, split);
    octree::balance_after_split(tree, fresh);
    ls = surface::carry_labels(before, ls, tree, pyramid);
    ASSERT_EQ(ls.size(), tree.size());
    for (std::size_t i = 0; i < tree.size(); ++i) {
      const octree::LabelSet want = pyramid.query(tree.anchor(i), tree.levels[i]);
      ASSERT_EQ(ls[i].n, want.n) << round << " " << i;
      ASSERT_EQ(ls[i].a, want.a) << round << " " << i;
      ASSERT_EQ(ls[i].b, want.b) << round << " " << i;
    }
    const auto kept = octree::kept_leaves(before, tree);
    kept_total += static_cast<std::size_t>(std::count_if(kept.begin(), kept.end(), [](std::int64_t x) { return x >= 0; }));
  }
  EXPECT_GT(tree.size(), 500u);
  EXPECT_GT(kept_total, 200u);  // most of each round's labels were carried, not asked again
}

namespace {
void expect_same_analysis(const surface::Analysis& x, const surface::Analysis& y, const std::string& what) {
  ASSERT_EQ(x.faces.size(), y.faces.size()) << what;
  for (std::size_t k = 0; k < x.faces.size(); ++k) {
    const auto &f = x.faces[k], &h = y.faces[k];
    ASSERT_TRUE(f.axis == h.axis && f.anchor == h.anchor && f.size == h.size && f.below == h.below && f.above == h.above)
        << what << ": face " << k;
    const auto &i = x.face_info[k], &j = y.face_info[k];
    ASSERT_TRUE(i.ok == j.ok && i.mid == j.mid && i.piece == j.piece && i.runs == j.runs) << what << ": face info " << k;
  }
  ASSERT_EQ(x.edges.size(), y.edges.size()) << what;
  for (std::size_t k = 0; k < x.edges.size(); ++k) {
    const auto &e = x.edges[k], &h = y.edges[k];
    ASSERT_TRUE(e.axis == h.axis && e.anchor == h.anchor && e.length == h.length && e.around == h.around &&
                e.full_in_all == h.full_in_all)
        << what << ": edge " << k;
    ASSERT_TRUE(x.edge_info[k].midpoint == y.edge_info[k].midpoint && x.edge_info[k].ok == y.edge_info[k].ok) << what << ": edge info " << k;
    ASSERT_EQ(x.find_edge(surface::element_key(e.axis, e.anchor, e.length)), static_cast<std::int64_t>(k)) << what;
  }
  EXPECT_EQ(x.leaf_face_offsets, y.leaf_face_offsets) << what;
  EXPECT_EQ(x.leaf_faces, y.leaf_faces) << what;
  EXPECT_EQ(x.split, y.split) << what;
  ASSERT_EQ(x.leaf_labels.size(), y.leaf_labels.size()) << what;
  for (std::size_t i = 0; i < x.leaf_labels.size(); ++i)
    ASSERT_TRUE(x.leaf_labels[i].n == y.leaf_labels[i].n && x.leaf_labels[i].a == y.leaf_labels[i].a &&
                x.leaf_labels[i].b == y.leaf_labels[i].b)
        << what << ": leaf " << i;
}
}  // namespace

// After splits (fidelity's, then a round's), the refinement updates the last
// full analysis instead of redoing it: the update must equal a full analysis
// of the new tree, element by element, also when updated twice in a row.
TEST(RefineAnalysis, UpdatedAnalysisEqualsTheFullOne) {
  const auto images = phantoms_and_random(24, 500, 6, 20);
  std::mt19937 rng(11);
  std::size_t kept_faces = 0, updates = 0;
  for (const auto& [im, name] : images) {
    const IsoGrid<3> iso = make_iso_grid(im);
    SurfaceOptions so;
    so.h_im = so.h_mi = 2.0;
    const surface::RefineOptions ro = surface::refine_options(so, iso);
    const surface::Refined rf = surface::refine(iso, ro);
    const octree::LabelPyramid<3> pyramid(rf.rooted, rf.tree.root_level);
    octree::LinearTree<3> tree = rf.tree;
    surface::Analysis an = surface::analyse(tree, rf.rooted, pyramid, false);
    for (int step = 0; step < 2; ++step) {
      // Split a few leaves (from none to about one in twelve), then balance.
      const unsigned every = step == 0 ? 12 : 40;
      std::vector<char> split(tree.size(), 0);
      for (auto& c : split) c = rng() % every == 0;
      std::vector<char> fresh;
      for (std::size_t i = 0; i < tree.size(); ++i)
        for (int c = 0; c < (split[i] && tree.levels[i] > 0 ? 8 : 1); ++c) fresh.push_back(split[i] && tree.levels[i] > 0);
      octree::LinearTree<3> next = octree::split_leaves(tree, split);
      octree::balance_after_split(next, fresh);
      ASSERT_TRUE(octree::is_balanced(next));
      const std::size_t before_faces = an.faces.size();
      an = surface::update_analysis(tree, std::move(an), next, rf.rooted, pyramid);
      tree = std::move(next);
      const surface::Analysis full = surface::analyse(tree, rf.rooted, pyramid, false);
      expect_same_analysis(an, full, name + " step " + std::to_string(step));
      kept_faces += std::min(before_faces, full.faces.size());
      ++updates;
    }
  }
  EXPECT_EQ(updates, 2 * images.size());
  EXPECT_GT(kept_faces, 0u);
}
