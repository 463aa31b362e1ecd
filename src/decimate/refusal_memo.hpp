// Collapses a -> b that cannot pass while a's star stays as it is.
//
// The quality, edge-length and stratum rules read only a's star (its
// tetrahedra, their labels and outer faces; fidelity's frozen flags are set
// once, at setup) and b, and points never move: once a -> b fails one of them,
// it fails again until a's star changes. The driver retries the edges of every vertex whose star,
// or whose neighbour's star, changed (the link, fidelity and embedding rules
// read b's side too), so the same hopeless direction came up again and again:
// on aal-half, 58 % of the quality refusals repeated one with a's star
// unchanged. The memo keeps, per vertex a, a few such targets b with the
// version of a's star they were refused in (the driver's `changed` stamp); a
// row whose version is stale says nothing. Skipping a remembered refusal never
// changes the mesh, only the work (tested: the same mesh with the memo off).
//
// Rows are written and read only for the vertex that moves, which only the
// block whose cube holds it touches: no two threads share a row.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

namespace hord::decimate {

struct RefusalMemo {
  static constexpr int kSlots = 2;
  struct Row {
    std::uint64_t version = 0;  // a's star version the targets were refused in
    std::array<std::int32_t, kSlots> to{-1, -1};
  };
  std::vector<Row> rows;

  explicit RefusalMemo(std::size_t vertices = 0) : rows(vertices) {}

  // Was a -> b refused while a's star had this version? (Vertex ids are >= 0:
  // an empty slot, -1, matches none.)
  bool refused(std::int32_t a, std::int32_t b, std::uint64_t version) const {
    const Row& r = rows[static_cast<std::size_t>(a)];
    if (r.version != version) return false;
    for (const std::int32_t t : r.to)
      if (t == b) return true;
    return false;
  }

  // a -> b was refused at this version of a's star. A newer version clears
  // the row; a full row drops its oldest target.
  void remember(std::int32_t a, std::int32_t b, std::uint64_t version) {
    Row& r = rows[static_cast<std::size_t>(a)];
    if (r.version != version) {
      r.version = version;
      r.to.fill(-1);
    }
    for (std::size_t k = kSlots - 1; k > 0; --k) r.to[k] = r.to[k - 1];
    r.to[0] = b;
  }

  std::size_t bytes() const { return rows.size() * sizeof(Row); }
};

}  // namespace hord::decimate
