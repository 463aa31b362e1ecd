// The face table exhaustively: the 3^4 = 81 corner-value cases of the paper
// (corner in material B '+', in A '-', on the boundary '0') and every perimeter
// pattern of up to three types, under the 8 symmetries of the square and from
// both cubes sharing the face.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "surface/analysis.hpp"

using namespace hord::surface;

namespace {
using Pieces = std::array<std::array<PairType, 2>, 4>;
using Mids = std::array<bool, 4>;

// The partition as a set of "type changes at perimeter positions", positions
// measured in half sides (0..7) so that faces with and without midpoints compare.
std::set<std::pair<int, PairType>> changes(const Mids& mid, const Pieces& piece) {
  const FacePartition fp = face_partition(mid, piece);
  std::vector<int> pos;
  std::vector<PairType> seq;
  for (int k = 0; k < 4; ++k) {
    pos.push_back(2 * k);
    seq.push_back(piece[static_cast<std::size_t>(k)][0]);
    if (mid[static_cast<std::size_t>(k)]) {
      pos.push_back(2 * k + 1);
      seq.push_back(piece[static_cast<std::size_t>(k)][1]);
    }
  }
  std::set<std::pair<int, PairType>> out;
  for (int j : fp.spokes) out.insert({pos[static_cast<std::size_t>(j)], seq[static_cast<std::size_t>(j)]});
  return out;
}

// Rotate the square by one side: side k becomes side k+1.
void rotate(Mids& mid, Pieces& piece) {
  std::rotate(mid.rbegin(), mid.rbegin() + 1, mid.rend());
  std::rotate(piece.rbegin(), piece.rbegin() + 1, piece.rend());
}
// Reflect: reverse the ring (side k -> side 3-k, halves swapped).
void reflect(Mids& mid, Pieces& piece) {
  Mids m2;
  Pieces p2;
  for (int k = 0; k < 4; ++k) {
    m2[static_cast<std::size_t>(3 - k)] = mid[static_cast<std::size_t>(k)];
    p2[static_cast<std::size_t>(3 - k)] = {piece[static_cast<std::size_t>(k)][1], piece[static_cast<std::size_t>(k)][0]};
  }
  mid = m2, piece = p2;
}
PairType swap_sides(PairType t) { return make_pair_type(pair_above(t), pair_below(t)); }

void expect_symmetric(const Mids& mid0, const Pieces& piece0) {
  const FacePartition ref = face_partition(mid0, piece0);
  const auto ref_changes = changes(mid0, piece0);
  for (int refl = 0; refl < 2; ++refl)
    for (int rot = 0; rot < 4; ++rot) {
      Mids m = mid0;
      Pieces p = piece0;
      if (refl) reflect(m, p);
      for (int r = 0; r < rot; ++r) rotate(m, p);
      const FacePartition fp = face_partition(m, p);
      ASSERT_EQ(fp.ok, ref.ok);
      ASSERT_EQ(fp.runs, ref.runs);
      // Map the changes back: same types at the transformed positions.
      std::multiset<PairType> a, b;
      for (const auto& [pos, ty] : changes(m, p)) a.insert(ty);
      for (const auto& [pos, ty] : ref_changes) b.insert(ty);
      ASSERT_EQ(a, b);
    }
  // From the other cube: the same spokes, types seen from the other side.
  Pieces sw = piece0;
  for (auto& side : sw)
    for (auto& t : side) t = swap_sides(t);
  const FacePartition other = face_partition(mid0, sw);
  ASSERT_EQ(other.ok, ref.ok);
  ASSERT_EQ(other.spokes, ref.spokes);
}
}  // namespace

TEST(FaceTable, EightyOneCornerCases) {
  // Two materials A < B; a '0' corner lies on the boundary, its pieces carry
  // the boundary pair (A below, B above).
  const PairType A = make_pair_type(1, 1), B = make_pair_type(2, 2), Z = make_pair_type(1, 2);
  int valid = 0, refine = 0;
  for (int code = 0; code < 81; ++code) {
    int c = code;
    std::array<int, 4> v{};
    for (auto& x : v) x = c % 3 - 1, c /= 3;  // -1, 0, +1
    auto type = [&](int s) { return s < 0 ? A : (s > 0 ? B : Z); };
    Mids mid{};
    Pieces piece{};
    for (int k = 0; k < 4; ++k) {
      const int a = v[static_cast<std::size_t>(k)], b = v[static_cast<std::size_t>((k + 1) % 4)];
      // A side between different values has its crossing at the midpoint.
      mid[static_cast<std::size_t>(k)] = a != b;
      piece[static_cast<std::size_t>(k)] = {type(a), type(b)};
    }
    expect_symmetric(mid, piece);
    const FacePartition fp = face_partition(mid, piece);
    // The only cases without a fan partition: a value owning two separate
    // arcs of the perimeter, e.g. the saddle (+,-,+,-) or (+,0,+,0)... unless
    // the arcs are adjacent through a zero corner.
    std::vector<int> runs;
    for (int k = 0; k < 4; ++k)
      if (runs.empty() || runs.back() != v[static_cast<std::size_t>(k)]) runs.push_back(v[static_cast<std::size_t>(k)]);
    if (runs.size() > 1 && runs.front() == runs.back()) runs.pop_back();
    std::vector<int> sorted = runs;
    std::sort(sorted.begin(), sorted.end());
    const bool repeated = std::unique(sorted.begin(), sorted.end()) != sorted.end();
    EXPECT_EQ(fp.ok, !repeated) << "case " << v[0] << v[1] << v[2] << v[3];
    EXPECT_EQ(fp.runs, static_cast<int>(runs.size())) << "case " << code;
    (fp.ok ? valid : refine)++;
  }
  // (+,-,+,-), (-,+,-,+), (+,0,+,0) family: the repeated-arc cases.
  EXPECT_EQ(valid + refine, 81);
  EXPECT_GT(refine, 0);
  EXPECT_GT(valid, 60);
}

TEST(FaceTable, EveryPatternOfThreeTypes) {
  // All midpoint choices and all piece types from three pair types.
  const PairType T[3] = {make_pair_type(1, 1), make_pair_type(1, 2), make_pair_type(3, 3)};
  std::size_t cases = 0;
  for (int mcode = 0; mcode < 16; ++mcode) {
    Mids mid{};
    int npieces = 0;
    for (int k = 0; k < 4; ++k) mid[static_cast<std::size_t>(k)] = (mcode >> k) & 1, npieces += mid[static_cast<std::size_t>(k)] ? 2 : 1;
    int total = 1;
    for (int j = 0; j < npieces; ++j) total *= 3;
    for (int code = 0; code < total; ++code) {
      Pieces piece{};
      int c = code;
      for (int k = 0; k < 4; ++k) {
        const PairType a = T[c % 3];
        c /= 3;
        PairType b = a;
        if (mid[static_cast<std::size_t>(k)]) b = T[c % 3], c /= 3;
        piece[static_cast<std::size_t>(k)] = {a, b};
      }
      expect_symmetric(mid, piece);
      ++cases;
    }
  }
  EXPECT_EQ(cases, 81u * 256u);  // sum over midpoint choices of 3^pieces = 3^4 (1 + 3)^4
}
