// Fidelity rules of a collapse a -> b (HORD §3.3, rule 2), per material L,
// against the reference (native) voxel faces:
//  - mesh_to_image_ok: every boundary triangle of L that moves is within
//    h(M,I) of L's reference faces (certified by the branch-and-bound engine);
//  - image_to_mesh: every reference face of L keeps a certificate that it is
//    within h(I,M) of L's boundary: a few "witness" triangles (the shortest
//    certifying prefix of its nearest ones). When a witness dies, the face is
//    certified again from the surviving witnesses and the triangles around b.
// Faces that no small witness set certifies freeze the vertices of their
// candidate triangles (they never move off their strata).
#pragma once
#include <array>
#include <cstdint>
#include <map>
#include <vector>

#include "check/distance_engine.hpp"
#include "check/face_blocks.hpp"
#include "check/fidelity_reference.hpp"
#include "decimate/embedding.hpp"
#include "decimate/mesh_state.hpp"
#include "geometry/bvh.hpp"

namespace hord::decimate {

constexpr int kWitnesses = 6;  // triangles remembered per reference face

// The reference faces of one entry: `face` alone (span 1), or the aligned
// block of span x span faces in its plane whose lowest one it is, when every
// one of them is a face of the material (one certificate for all of them:
// on an image upsampled 2x every native face is such a block of four).
struct WitnessEntry {
  std::int32_t material;
  std::int32_t face;  // index into the reference's faces
  std::array<TriKey, kWitnesses> w;
  std::int8_t n;
  std::uint8_t span = 1;
};

// A boundary triangle (b, x, y) after the collapse, with its two labels.
struct MovedTriangle {
  TriKey t;
  std::array<std::int32_t, 2> labels;
};

// A unit of witness entries: the aligned block of 2 x 2 reference faces of a
// material in one plane whose lowest face is faces[0] (span 2; faces at the
// offsets (0,0), (1,0), (0,1), (1,1) along the plane's axes a + 1, a + 2),
// or one face (span 1, faces[0]; -1 elsewhere). Faces are indices into the
// reference's faces.
using WitnessUnit = detail::FaceBlock<3>;

// The units of one material's faces `ids` (indices into `faces`), ordered by
// their first face in `ids`: each face in exactly one. A face whose aligned
// block of four is all the material's (`T.member`) is in that block's unit
// when the bound can hold a block (h_im >= twice the faces' longer side in
// u-space, `scale`); any other face is a unit of its own.
std::vector<WitnessUnit> witness_units(const std::vector<detail::ImageFace<3>>& faces, const std::vector<std::int32_t>& ids,
                                       const detail::engine::FaceTargets<3>& T, const Vec<3>& scale, double h_im);

class FidelityWitnesses {
 public:
  void setup(const State& s, const detail::FidelityReference<3>& ref, double h_im, double h_mi, Label background) {
    setup(s, labelled_faces(s), ref, h_im, h_mi, background);
  }
  // The same from the mesh's labelled faces (labelled_faces(s)).
  void setup(const State& s, const std::vector<LabelledFace>& faces, const detail::FidelityReference<3>& ref, double h_im,
             double h_mi, Label background);
  bool frozen(std::int32_t v) const { return frozen_[static_cast<std::size_t>(v)] != 0; }

  bool mesh_to_image_ok(const State& s, const std::vector<MovedTriangle>& moved) const;

  // The entries that lose a witness (one holding a), certified again from
  // their surviving witnesses, `moved`, and b's boundary triangles; written to
  // `updates`. no: some face cannot be certified; unknown: an entry or
  // witness lies outside the region (the collapse is left for a later pass).
  // `failed` (optional, per a): the entry that failed last, tried first and
  // updated on a failure; it changes the cost, never the answer.
  Tri image_to_mesh(const State& s, std::int32_t a, const Star& b, const std::vector<MovedTriangle>& moved,
                    const Region& r, std::vector<std::pair<std::int32_t, WitnessEntry>>& updates,
                    std::int32_t* failed = nullptr) const;
  // Applies image_to_mesh's updates for the collapse of a.
  void commit(const std::vector<std::pair<std::int32_t, WitnessEntry>>& updates, std::int32_t a);

  std::size_t entries() const { return entries_.size(); }
  const WitnessEntry& entry(std::int32_t id) const { return entries_[static_cast<std::size_t>(id)]; }
  // The entries listed for vertex v (those with a witness through it, each once), in list order.
  std::vector<std::int32_t> entries_through(std::int32_t v) const {
    return {entries_of_.begin(static_cast<std::size_t>(v)), entries_of_.end(static_cast<std::size_t>(v))};
  }
  std::size_t bytes() const;
  // The u-space rectangle of the faces of an entry (face, span).
  geom::BoxFace<3> entry_rect(std::int32_t face, int span) const;

 private:
  bool is_material(std::int32_t l) const { return l != kOutside && l != static_cast<std::int32_t>(background_); }
  bool certify_entry(const State& s, std::int32_t face, int span, std::vector<TriKey>& cand, std::array<TriKey, kWitnesses>& out,
                     std::int8_t& n) const;
  bool nearest_certifies(const State& s, const geom::BoxFace<3>& rect, const geom::Bvh<3>& bvh, const std::vector<TriKey>& tl,
                         TriKey& out) const;
  void add_refs(std::int32_t id);

  const detail::FidelityReference<3>* ref_ = nullptr;
  double h_im_ = 1, h_mi_ = 1;
  Label background_ = 0;
  std::map<std::int32_t, detail::engine::FaceTargets<3>> image_;  // material -> its reference faces (M -> I)
  std::vector<WitnessEntry> entries_;
  VertexLists entries_of_;  // vertex -> the entries with a witness through it, each once
  std::vector<char> frozen_;
};

}  // namespace hord::decimate
