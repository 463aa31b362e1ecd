// Deciding, for a balanced octree over a label image, which leaves must split
// so that the coarse surface (fans from leaf centres over the patterns of the
// minimal faces) is equivalent to the image boundary cell by cell:
//
// - leaves hold at most two materials; the image boundary inside a closed leaf
//   is one disk (the single manifold condition); for two materials their
//   interface inside the leaf is one properly embedded disk;
// - along every minimal edge the cyclic 4-tuple of voxel labels around it
//   changes at most once; a change puts a vertex at the edge's midpoint, which
//   is allowed only on an edge that is a full edge of every leaf around it
//   (so the fill never sees quarter points);
// - on every minimal face the (below, above) label pairs of its pixels form a
//   cone-like partition: one region per run of the perimeter pattern (at most
//   four runs of distinct pairs), no pinches, one interior junction point when
//   three or four regions meet. The coarse face is the fan from the face centre
//   whose sectors take the pattern's pairs;
// - every two-material leaf's surface sectors split into one connected region
//   per material, separated by a single simple cycle.
// One-voxel leaves never split: their surface is the voxel faces themselves.
#pragma once
#include <algorithm>
#include <array>
#include <cassert>
#include <cstdint>
#include <string>
#include <vector>

#include "octree/label_summary.hpp"
#include "octree/rooted_grid.hpp"
#include "surface/skeleton.hpp"
#include "util/flat_key_index.hpp"

namespace hord::surface {

using octree::LabelSet;
using octree::Lattice;
using octree::RootedGrid;

using PairType = std::uint32_t;  // (label below << 16) | label above
inline Label pair_below(PairType t) { return static_cast<Label>(t >> 16); }
inline Label pair_above(PairType t) { return static_cast<Label>(t & 0xffff); }
inline PairType make_pair_type(Label below, Label above) { return (PairType(below) << 16) | above; }

struct EdgeInfo {
  bool midpoint = false;  // a vertex at the midpoint
  bool ok = true;
};

// The coarse pattern of a minimal face (3D): four sides c_k -> c_{k+1} with
// corners c0 = (0,0), c1 = (s,0), c2 = (s,s), c3 = (0,s) in the (axis+1,
// axis+2) plane; each side has a midpoint vertex or not; each half side (or
// whole side) carries the pair type of the sector over it.
struct FaceInfo {
  bool ok = true;
  std::array<bool, 4> mid{};
  std::array<std::array<PairType, 2>, 4> piece{};  // [side][half]; both halves equal without midpoint
  int runs = 1;
};

// Up to 8 entries stored inline, one per perimeter vertex of a face (4
// corners, 4 side midpoints): a face's fan is built for every face of every
// analysed leaf, and growing vectors for it was most of face_fan's cost.
template <class T>
struct PerimeterArray {
  std::array<T, 8> v{};
  std::uint8_t n = 0;
  void push_back(const T& x) {
    assert(n < 8);
    v[n++] = x;
  }
  std::size_t size() const { return n; }
  bool empty() const { return n == 0; }
  const T& operator[](std::size_t k) const { return v[k]; }
  T& operator[](std::size_t k) { return v[k]; }
  const T* begin() const { return v.data(); }
  const T* end() const { return v.data() + n; }
  T* begin() { return v.data(); }
  T* end() { return v.data() + n; }
  bool operator==(const PerimeterArray& o) const { return n == o.n && std::equal(begin(), end(), o.begin()); }
};

// The face table: from the perimeter pattern of a minimal face (which sides
// have a midpoint vertex, and the pair type over each piece) the fan partition
// it gets. The spokes of the fan to the perimeter vertices where the type
// changes are the intersection edges; the partition is valid unless a type
// owns two separate arcs of the perimeter (the saddle), which no fan from the
// centre can represent: then the face is refined.
struct FacePartition {
  bool ok = true;
  int runs = 1;                         // cyclic runs of the perimeter types
  PerimeterArray<int> spokes;           // perimeter vertex indices (in ring order) where the type changes
};
FacePartition face_partition(const std::array<bool, 4>& mid, const std::array<std::array<PairType, 2>, 4>& piece);

// Why leaves were split, for reports.
struct SplitReasons {
  std::int64_t materials = 0, manifold = 0, interface_disk = 0, edges = 0, faces = 0, cycle = 0;
};

struct Analysis {
  std::vector<LabelSet> leaf_labels;
  std::vector<MinFace<3>> faces;
  std::vector<FaceInfo> face_info;
  std::vector<MinEdge> edges;
  std::vector<EdgeInfo> edge_info;
  // Minimal faces on the surface of each leaf, compressed rows (in face order).
  std::vector<std::int64_t> leaf_face_offsets;
  std::vector<std::int32_t> leaf_faces;
  util::FlatKeyIndex edge_index;  // element_key -> edge
  // The edge with this element_key, or -1.
  std::int64_t find_edge(std::uint64_t key) const { return edge_index.find(key); }
  std::vector<char> split;  // per leaf
  SplitReasons reasons;
  std::size_t splits() const;
};

std::uint64_t element_key(int axis, const Point<3>& anchor, std::int32_t size);

// Frees the minimal edges and their index: about 40 % of the analysis, which
// only the analysis itself and update_analysis read (the surface and the fill
// read the faces). An analysis without them cannot be updated.
inline void release_edges(Analysis& an) {
  an.edges = {};
  an.edge_info = {};
  an.edge_index = util::FlatKeyIndex();
}

// Analyses the whole tree (parallel). `pyramid` answers the labels of a leaf.
// With `leaf_conditions` false only the minimal edges and faces are analysed
// (what the surface needs): the refinement loop has checked every leaf's own
// conditions incrementally on this very tree (analyse_leaves), from the same
// face analysis; a test holds the two to agreeing.
Analysis analyse(const LinearTree<3>& tree, const RootedGrid<3>& grid, const octree::LabelPyramid<3>& pyramid,
                 bool leaf_conditions = true);

// The analysis of `tree` without the leaf conditions (what analyse(tree, grid,
// pyramid, false) gives: tested), from `an`, that of `before`, of which `tree`
// is a refinement (leaves split, none merged). Faces and edges whose leaves
// are all unchanged are kept and renumbered; only those beside (around) a new
// leaf, or beside a leaf touching one, are analysed again; a kept face that
// failed marks its leaves again, so `split` and `reasons` are the full ones.
Analysis update_analysis(const LinearTree<3>& before, Analysis&& an, const LinearTree<3>& tree, const RootedGrid<3>& grid,
                         const octree::LabelPyramid<3>& pyramid);

// Incremental analysis: the conditions of the listed leaves only, computed from
// probes around each leaf (no global skeleton). Leaves to split are marked in
// `split` (a failing shared face marks the leaves as small as it on both sides).
// `voxels_ok` (optional, one flag per leaf) remembers across rounds which
// leaves passed the conditions that depend on the image alone, given the
// leaf's cube (the image faces in the closed leaf, including those against the
// voxels just outside it, form one disk; each material of a two-material leaf
// is one component with χ = 1): they are skipped there, and leaves that pass
// get their flag set. carry_voxel_flags moves the flags to a refined tree.
void analyse_leaves(const LinearTree<3>& tree, const RootedGrid<3>& grid, const octree::LabelPyramid<3>& pyramid,
                    const std::vector<LabelSet>& labels,
                    const std::vector<std::uint32_t>& leaves, std::vector<char>& split, SplitReasons& reasons,
                    std::vector<char>* voxels_ok = nullptr);

// The flags of `before`'s leaves on `after`'s: a leaf keeps its flag when the
// same cube (anchor and level) is a leaf of both, else it gets 0.
std::vector<char> carry_voxel_flags(const LinearTree<3>& before, const std::vector<char>& flags, const LinearTree<3>& after);

// The labels of `after`'s leaves (a refinement of `before`, whose leaves'
// labels are `labels`): a leaf that is the same cube in both keeps its
// labels, the others are asked of the pyramid. The same as querying every
// leaf (the refinement's rounds did, 300 K leaves a round on liver).
std::vector<LabelSet> carry_labels(const LinearTree<3>& before, const std::vector<LabelSet>& labels, const LinearTree<3>& after,
                                   const octree::LabelPyramid<3>& pyramid);

// The surface sectors of leaf i: for each of its faces' minimal faces, the fan
// triangles (face centre, v, w) in half-voxel lattice coordinates, with the
// leaf's own label on each.
struct Sector {
  Lattice<3> centre, v, w;
  Label label;        // the leaf's label on this sector
  Label other;        // the label on the other side of the face
};
std::vector<Sector> leaf_sectors(const LinearTree<3>& tree, const Analysis& an, std::size_t leaf);

// The edges of a leaf's sectors, each with the two sectors sharing it (the
// sectors tile the closed cube surface). `closed` is false if some edge is not
// shared by exactly two sectors.
struct SectorEdge {
  Lattice<3> a, b;  // a < b
  int s0, s1;
};
std::vector<SectorEdge> sector_edges(const std::vector<Sector>& sectors, bool* closed);

// Perimeter vertices and sector types of minimal face f, in cyclic order.
struct FaceFan {
  Lattice<3> centre;
  PerimeterArray<Lattice<3>> ring;  // perimeter vertices
  PerimeterArray<PairType> sector;  // sector k spans ring[k] -> ring[k+1]
};
FaceFan face_fan(const MinFace<3>& f, const FaceInfo& info);

}  // namespace hord::surface
