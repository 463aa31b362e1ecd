// Topology rules of a collapse a -> b (HORD §3.3, topology rule 2, made
// precise): the link condition of Dey, Edelsbrunner, Guha and Nekhayev holds on
// every complex whose topology must survive, each closed off by a dummy vertex
// coned over its boundary:
//  - tet_link_ok: the tetrahedral complex;
//  - surface_link_ok: a surface complex (the triangles selected by a predicate,
//    e.g. one interface, or one material's whole boundary);
//  - region_link_ok: one material's tetrahedra;
// plus two rules the link condition alone does not give:
//  - interfaces_stay_apart: the tetrahedra that vanish (those on ab) must not
//    join two different interfaces into a new one;
//  - junction_curve_ok: on a junction curve, a and b share no curve neighbour.
#pragma once
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "decimate/mesh_state.hpp"
#include "decimate/strata.hpp"

namespace hord::decimate {

using Key2 = std::pair<std::int32_t, std::int32_t>;
using Key3 = std::array<std::int32_t, 3>;
inline Key2 k2(std::int32_t x, std::int32_t y) { return x < y ? Key2{x, y} : Key2{y, x}; }

struct LinkScratch {
  std::vector<std::uint32_t> mark;  // per vertex: epoch plus flags (tet_link_ok, surface_link_ok)
  std::uint32_t epoch = 0;
  std::vector<Key2> fa, fb;  // surface_link_ok: a's and b's S triangles, as their edges opposite a and b
  Star sa, sb;               // region_link_ok: sub-stars (one material's tetrahedra)
};

bool tet_link_ok(const State& s, const Star& a, const Star& b, LinkScratch& scratch);

// `in` selects the faces of the surface complex.
bool surface_link_ok(const Star& a, const Star& b, const std::function<bool(const Face&)>& in, LinkScratch& scratch);

bool region_link_ok(const State& s, const Star& a, const Star& b, std::int32_t label, LinkScratch& scratch);

bool interfaces_stay_apart(const State& s, const Star& a, const Star& b);

bool junction_curve_ok(const State& s, const Star& a, const Star& b, const Stratum& sa);

// All of the above for a boundary vertex a (of stratum sa) moving to b.
bool boundary_links_ok(const State& s, const Star& a, const Star& b, const Stratum& sa, LinkScratch& scratch);

}  // namespace hord::decimate
