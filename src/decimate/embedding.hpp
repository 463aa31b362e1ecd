// Embedding rules of a collapse a -> b on the outer boundary (the faces
// against the unmeshed outside): the collapse may not fold the boundary
// (no_fold) nor make it run into another part of itself (outer_clash). Inside
// the mesh, positive orientation of every moved tetrahedron (quality_rule)
// and the link condition already keep the mesh embedded.
#pragma once
#include <cstdint>
#include <vector>

#include "decimate/mesh_state.hpp"

namespace hord::decimate {

enum class Tri : std::uint8_t { yes, no, unknown };  // unknown: it would read outside the region

// The outer boundary as a spatial index: a uniform grid of cells, each listing
// the faces (vertex triples) overlapping it, kept exact through collapses
// (update_for_collapse); a listed face that is no longer on the outer
// boundary (edited by hand, as tests do) is skipped. Cells are aligned with
// block regions, so blocks edit disjoint cells.
class OuterBoundary {
 public:
  // `cell` in half voxels; it must divide the block regions' bounds.
  void build(const State& s, int root_level, std::int32_t cell) { build(s, labelled_faces(s), root_level, cell); }
  // The same from the mesh's labelled faces (labelled_faces(s)).
  void build(const State& s, const std::vector<LabelledFace>& faces, int root_level, std::int32_t cell);
  // Adds t; the cells it was added to are appended to `cells` (if given).
  void insert(const State& s, const TriKey& t, std::vector<std::size_t>* cells = nullptr);
  // Removes t's records (a face that stops being on the outer boundary), so
  // that clash does not test stale faces: left in place they were two thirds
  // of the faces whose boxes met a new triangle's.
  void erase(const State& s, const TriKey& t);
  // Keeps the index exact through the collapse a -> b (`sa`: a's star), called
  // before the mesh changes. Only a's outer faces (a, x, y) change the outer
  // boundary: (a, x, y) goes; (b, x, y) comes, unless the tetrahedron holding
  // (a, x, y) also holds b and dies: then (b, x, y) flips (an outer face of
  // that tetrahedron goes, an inner one comes out). An inner face of a changes
  // nothing (its two tetrahedra trade places around (b, x, y); the link
  // condition excludes gluing).
  void update_for_collapse(const State& s, const Star& sa, std::int32_t b, const Region& r);
  // The faces listed (each once, sorted; for tests).
  std::vector<TriKey> records() const;
  // Is t still a face of exactly one alive tetrahedron? (Reads the star of
  // one of its vertices that lies in the region, else unknown.)
  Tri is_outer(const State& s, const TriKey& t, const Region& r) const;
  // Does the new triangle t meet the outer boundary other than along its
  // edges (faces holding `dying` excluded)? yes = clash.
  Tri clash(const State& s, const TriKey& t, std::int32_t dying, const Region& r) const;
  std::int32_t cell_size() const { return cell_; }
  std::size_t bytes() const { return cells_.bytes(); }

 private:
  template <class F>
  void for_cells(const State& s, const TriKey& t, F&& f) const;
  // Per face: its vertices, then its box packed relative to the cell
  // (pack_box), so the box test reads the cell's own list, not far points.
  static constexpr int kRecord = 4;
  std::int32_t pack_box(const L3& lo, const L3& hi, std::size_t c) const;
  L3 cell_origin(std::size_t c) const;  // the low corner of cell c
  std::int32_t cell_ = 8, per_axis_ = 1;
  VertexLists cells_;  // cell -> records
};

// Around the edge p -> q (exact, on lattice points off the edge line): x and
// y point the same way (coplanar with the edge, on the same side of it).
bool same_direction_around(const L3& p, const L3& q, const L3& x, const L3& y);
// r lies in the half-open sector [x, y) swept counterclockwise about q - p,
// for a sector of angle in (0, π) (orient(p, q, x, y) > 0).
bool in_sector_around(const L3& p, const L3& q, const L3& x, const L3& y, const L3& r);

// After the collapse, the tetrahedra around every edge of the moved ones turn
// by exactly 2π (interior edge) or less than 2π (boundary edge). Decided
// exactly by counting how often the sectors cover one direction; stars whose
// sectors do not chain (a face in three tetrahedra, two fans around an edge)
// fall back to summing the angles in floating point. `sa` is a's star with
// its faces (Star::build); the mesh is assumed to turn correctly before.
bool no_fold(const State& s, std::int32_t a, std::int32_t b, const Star& sa);

}  // namespace hord::decimate
