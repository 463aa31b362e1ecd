#include "check/fidelity_reference.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "check/distance_engine.hpp"

namespace hord::detail {

template <int D>
double FidelityReference<D>::face_diameter() const {
  double best = 0;
  for (int a = 0; a < D; ++a) {
    double d2 = 0;
    for (int b = 0; b < D; ++b)
      if (b != a) d2 += scale[b] * scale[b];
    best = std::max(best, std::sqrt(d2));
  }
  return best;
}

template <int D>
FidelityReference<D> fidelity_reference(const IsoGrid<D>& iso, Label background, bool native) {
  FidelityReference<D> ref;
  ref.native = native;
  if (native && !iso.identity) {
    ref.grid.image = iso.image;
    ref.grid.dims = iso.image->dims;
    ref.grid.cell = iso.cell;
    ref.grid.identity = true;
    ref.grid.ratio.fill(1.0);
    ref.grid.frame = iso.image->frame;
    ref.scale = iso.ratio;
    ref.offsets = lattice_offsets(iso);
  } else {
    ref.grid = iso;
    ref.scale.fill(1.0);
  }
  std::vector<Label> storage;
  ref.faces = image_faces(ref.grid, grid_labels(ref.grid, storage), background);
  return ref;
}

template <int D>
Vec<D> lattice_offsets(const IsoGrid<D>& iso) {
  Vec<D> e{};
  if (iso.identity) return e;
  for (int a = 0; a < D; ++a) {
    const auto& map = iso.map[a];
    const double r = iso.ratio[a];
    const std::int64_t n = iso.image->dims[a];
    // Native plane k (between voxels k-1 and k) lands on the iso plane j_k, the
    // number of iso cells mapped below k; plane n on the grid's far side.
    std::int64_t j = 0;
    for (std::int64_t k = 0; k <= n; ++k) {
      while (j < static_cast<std::int64_t>(map.size()) && map[static_cast<std::size_t>(j)] < k) ++j;
      const double jk = k == n ? static_cast<double>(map.size()) : static_cast<double>(j);
      e[a] = std::max(e[a], std::abs(jk - static_cast<double>(k) * r));
    }
  }
  return e;
}

template <int D>
double lattice_offset_bound(const IsoGrid<D>& iso) {
  const auto e = lattice_offsets(iso);
  double s = 0;
  for (int a = 0; a < D; ++a) s += e[a] * e[a];
  return std::sqrt(s);
}

template <int D>
double resampling_distance(const IsoGrid<D>& iso, Label background, double tolerance) {
  if (iso.identity) return 0.0;
  const auto e = lattice_offsets(iso);
  bool exact = true;
  for (int a = 0; a < D; ++a) exact &= e[a] == 0.0;
  if (exact) return 0.0;
  using namespace engine;
  const auto nat = fidelity_reference(iso, background, true);
  const auto res = fidelity_reference(iso, background, false);
  std::map<Label, std::pair<std::vector<std::int32_t>, std::vector<std::int32_t>>> per;  // label -> (native, resampled)
  for (std::size_t i = 0; i < nat.faces.size(); ++i)
    for (Label l : {nat.faces[i].below, nat.faces[i].above})
      if (l != background) per[l].first.push_back(static_cast<std::int32_t>(i));
  for (std::size_t i = 0; i < res.faces.size(); ++i)
    for (Label l : {res.faces[i].below, res.faces[i].above})
      if (l != background) per[l].second.push_back(static_cast<std::int32_t>(i));
  double worst = 0;
  for (const auto& [label, ids] : per) {
    FaceTargets<D> tn, tr;
    tn.build(nat.faces, ids.first, nat.grid.dims, nat.scale, &nat.grid, label, background);
    tr.build(res.faces, ids.second, res.grid.dims, res.scale, &res.grid, label, background);
    std::vector<BoxPiece<D>> pn, pr(ids.second.size());
    for (std::size_t k = 0; k < tn.size(); ++k)
      for_each_lattice_piece<D>(tn.rect_of(k), [&](const geom::BoxFace<D>& q) { pn.push_back(BoxPiece<D>::from(q)); });
    for (std::size_t k = 0; k < pr.size(); ++k) pr[k] = BoxPiece<D>::from(tr.rect_of(k));
    for (const auto& d : {directed<D>(pn, tr, tolerance), directed<D>(pr, tn, tolerance)})
      if (d.defined) worst = std::max(worst, d.hi);
  }
  return worst;
}

template struct FidelityReference<2>;
template struct FidelityReference<3>;
template FidelityReference<2> fidelity_reference(const IsoGrid<2>&, Label, bool);
template FidelityReference<3> fidelity_reference(const IsoGrid<3>&, Label, bool);
template Vec<2> lattice_offsets<2>(const IsoGrid<2>&);
template Vec<3> lattice_offsets<3>(const IsoGrid<3>&);
template double lattice_offset_bound(const IsoGrid<2>&);
template double lattice_offset_bound(const IsoGrid<3>&);
template double resampling_distance(const IsoGrid<2>&, Label, double);
template double resampling_distance(const IsoGrid<3>&, Label, double);

}  // namespace hord::detail
