// Components and Euler characteristics of many small closed complexes at once.
//
// Each input cell belongs to a group (an interface, a material boundary); cells
// of a group are closed k-cells given by their vertices (a quad in cyclic order,
// a triangle, or a segment). Two cells touching at a vertex are connected.
// For each group the result lists the χ = V − E (+ F) of each component.
#pragma once
#include <array>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "hord/topology.hpp"

namespace hord::detail {

// K = vertices per cell: 4 (quads), 3 (triangles) or 2 (segments). Vertex
// ids are any integers: packed lattice points (64 bits), or a mesh's vertex
// indices (32 bits: half the memory of the whole mesh's boundary, which is
// refinement's peak).
template <int K, class Id = std::int64_t>
struct GroupedCell {
  std::int32_t group;
  std::array<Id, K> v;
};

template <int K, class Id = std::int64_t>
std::vector<ComplexInvariants> complex_invariants(std::vector<GroupedCell<K, Id>> cells, std::int32_t num_groups);

// The interfaces' records, in the order of their label pairs: each pair's
// group in `inv` (complex_invariants' result) and its facet count.
template <class L>
std::vector<InterfaceTopology> interface_topologies(const std::map<std::pair<L, L>, std::int32_t>& pair_group,
                                                    const std::vector<std::int64_t>& group_facets,
                                                    const std::vector<ComplexInvariants>& inv) {
  std::vector<InterfaceTopology> out;
  for (const auto& [key, id] : pair_group) {
    InterfaceTopology t;
    t.a = key.first;
    t.b = key.second;
    t.facets = group_facets[static_cast<std::size_t>(id)];
    t.complex = inv[static_cast<std::size_t>(id)];
    out.push_back(t);
  }
  return out;
}

// Union-find with path halving, on a flat array.
struct UnionFind {
  std::vector<std::int32_t> parent;
  explicit UnionFind(std::size_t n = 0) { reset(n); }
  void reset(std::size_t n) {
    parent.resize(n);
    for (std::size_t i = 0; i < n; ++i) parent[i] = static_cast<std::int32_t>(i);
  }
  std::int32_t find(std::int32_t x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      auto& p = parent[static_cast<std::size_t>(x)];
      p = parent[static_cast<std::size_t>(p)];
      x = p;
    }
    return x;
  }
  void unite(std::int32_t a, std::int32_t b) {
    a = find(a), b = find(b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    parent[static_cast<std::size_t>(a)] = b;  // smaller root wins: deterministic
  }
};

}  // namespace hord::detail
