// Strata of the decimation (HORD §3.3, topology rule 1): a boundary vertex
// moves only inside its stratum. Interior vertices move freely; a vertex on an
// A|B interface only along an edge with exactly A and B around it; a vertex on
// an A|B|C junction curve only along that curve; every other vertex (four or
// more materials, an interface that is not a disk around it) never moves.
#pragma once
#include <cstdint>
#include <vector>

#include "decimate/mesh_state.hpp"

namespace hord::decimate {

enum Kind : std::uint8_t { kInterior, kInterface, kJunction, kFixed };

struct Stratum {
  Kind kind = kFixed;
  std::vector<std::int32_t> mats;  // sorted material set around the vertex (kOutside included)
};

// The materials (kOutside for the outer boundary) around edge ab, sorted; from
// a's star.
std::vector<std::int32_t> labels_around_edge(const State& s, std::int32_t b, const Star& a);

// The stratum of a's star.
Stratum classify(const State& s, const Star& a);

// Rule: may a move to b? `frozen` vertices (whose h(I,M) certificate needs
// many triangles) stay put unless interior.
bool stratum_allows(const State& s, const Star& a, std::int32_t b, const Stratum& sa, bool frozen);

}  // namespace hord::decimate
