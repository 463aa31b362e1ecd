// HORD §3.3 in 2D: decimation of the filled quadtree mesh by half-edge
// collapse a -> b (coordinates stay on the half-pixel lattice, every predicate
// is exact). A collapse is accepted only if
//  1. quality: every moved triangle is counter-clockwise and all its angles are
//     at least the bound;
//  2. fidelity, per material L: every moved boundary segment of L is certified
//     within h(M,I) of L's pixel edges; every pixel edge of L whose witnesses
//     (the segments certifying it within h(I,M)) moved is certified again by the
//     surviving witnesses and the new segments;
//  3. topology: a boundary vertex moves only along its curve (a vertex on an
//     A|B interface along an A|B edge; junctions of three or more materials and
//     pinch points never move); the link condition (Dey-Edelsbrunner-Guha-
//     Nekhayev) holds on the triangle complex, on each material's region and
//     boundary and on the interface curve; the interface edges after the
//     collapse are exactly the images of those before (no two merge, none
//     appears or changes its materials);
//  4. embedding: a collapse on the outer boundary sweeps a triangle that no
//     other part of the outer boundary (nor a neighbour of the vertex) enters,
//     and leaves every vertex it touches turning by 2π (inside) or less (on
//     the outer boundary): no fold.
// Shortest edges first, repeated until no collapse is accepted. Sequential, so
// the result does not depend on the thread count.
#pragma once
#include <functional>
#include <vector>

#include "check/boundary_elements.hpp"
#include "check/fidelity_reference.hpp"
#include "decimate/decimate.hpp"
#include "fill/fill_2d.hpp"
#include "octree/rooted_grid.hpp"

namespace hord::decimate {

struct Input2 {
  const IsoGrid<2>* grid = nullptr;
  const octree::RootedGrid<2>* rooted = nullptr;
  const detail::FidelityReference<2>* ref = nullptr;  // the pixel edges fidelity refers to (native)
};

// Decimates `mesh` in place (compacted on return). Options::single_manifold is
// not used in 2D (the link conditions and the interface rule keep every
// curve's topology; `hord check` verifies the result).
Stats decimate_2d(fill::LatticeTris& mesh, const Input2& input, const Options& options);

}  // namespace hord::decimate
