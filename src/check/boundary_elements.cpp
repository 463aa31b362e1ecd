#include "boundary_elements.hpp"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>

#include "hord/mesh_adjacency.hpp"
#include "util/concatenate.hpp"

namespace hord::detail {

template <int D>
std::vector<Label> grid_labels(const IsoGrid<D>& g) {
  std::vector<Label> lab(static_cast<std::size_t>(g.size()));
  if (g.identity) {
    lab = g.image->labels;
    return lab;
  }
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, g.size(), 1 << 16), [&](const auto& r) {
    for (std::int64_t k = r.begin(); k != r.end(); ++k) {
      IVec<D> j{};
      std::int64_t t = k;
      for (int a = 0; a < D; ++a) j[a] = t % g.dims[a], t /= g.dims[a];
      lab[static_cast<std::size_t>(k)] = g.at(j);
    }
  });
  return lab;
}

template <int D>
std::vector<ImageFace<D>> image_faces(const IsoGrid<D>& g, const std::vector<Label>& lab, Label background) {
  const IVec<D> dims = g.dims;
  // Voxel rows along axis 0 that hold a label other than the background: a
  // lattice row whose voxel rows are all background has no face (most of a
  // segmentation's box).
  const std::int64_t voxel_rows = g.size() / dims[0];
  std::vector<char> labelled(static_cast<std::size_t>(voxel_rows), 0);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, voxel_rows, 256), [&](const auto& r) {
    for (std::int64_t row = r.begin(); row != r.end(); ++row) {
      const Label* l = lab.data() + row * dims[0];
      labelled[static_cast<std::size_t>(row)] = std::any_of(l, l + dims[0], [&](Label x) { return x != background; });
    }
  });
  tbb::combinable<std::vector<ImageFace<D>>> local;
  // Parallel over the slowest axis; every face lies at some p with
  // p[a] in [0, dims[a]] along its normal axis and p[b] < dims[b] otherwise.
  // A lattice row (p[1..D-1] fixed) compares, for axis 0, the voxels along its
  // own voxel row and, for axis a > 0, that row with the one below along a.
  const std::int64_t top = dims[D - 1] + 1;
  tbb::parallel_for(std::int64_t(0), top, [&](std::int64_t last) {
    auto& out = local.local();
    IVec<D> p{};
    p[D - 1] = last;
    std::int64_t rest = 1;
    for (int a = 1; a < D - 1; ++a) rest *= dims[a] + 1;
    auto at = [&](std::int64_t row, std::int64_t x) {
      return row >= 0 && x >= 0 && x < dims[0] ? lab[static_cast<std::size_t>(row * dims[0] + x)] : background;
    };
    for (std::int64_t r = 0; r < rest; ++r) {
      if (r > 0)  // the next row of the layer: coordinates carried, no division
        for (int a = 1; a < D - 1; ++a) {
          if (++p[a] <= dims[a]) break;
          p[a] = 0;
        }
      const std::int64_t own = voxel_row<D>(p, dims);
      const bool own_labelled = own >= 0 && labelled[static_cast<std::size_t>(own)];
      if (own_labelled)
        for (std::int64_t x = 0; x <= dims[0]; ++x) {
          const Label below = at(own, x - 1), above = at(own, x);
          if (below != above) {
            p[0] = x;
            out.push_back({below, above, 0, p});
          }
        }
      for (int a = 1; a < D; ++a) {
        bool ok = true;
        for (int b = 1; b < D; ++b)
          if (b != a && p[b] >= dims[b]) ok = false;
        if (!ok) continue;
        IVec<D> q = p;
        q[a] -= 1;
        const std::int64_t under = voxel_row<D>(q, dims), over = p[a] < dims[a] ? own : -1;
        if (!(own_labelled && over >= 0) && !(under >= 0 && labelled[static_cast<std::size_t>(under)])) continue;
        for (std::int64_t x = 0; x < dims[0]; ++x) {
          const Label below = at(under, x), above = at(over, x);
          if (below != above) {
            p[0] = x;
            out.push_back({below, above, a, p});
          }
        }
      }
    }
  });
  std::vector<ImageFace<D>> faces = util::concatenate(local);
  // Deterministic order regardless of thread scheduling (a total order on
  // faces: any sort gives the same result).
  tbb::parallel_sort(faces.begin(), faces.end(), [](const ImageFace<D>& x, const ImageFace<D>& y) {
    if (x.p != y.p) return x.p < y.p;
    return x.axis < y.axis;
  });
  return faces;
}

template <int D>
std::vector<MeshFacet<D>> mesh_boundary_facets(const Mesh<D>& mesh, const std::vector<std::int32_t>& nb,
                                               const std::vector<char>& use, std::int32_t background) {
  // In fixed chunks of cells, concatenated in chunk order: the cell order,
  // whatever the scheduling.
  constexpr std::size_t kChunk = std::size_t(1) << 14;
  const std::size_t chunks = (mesh.cells.size() + kChunk - 1) / kChunk;
  std::vector<std::vector<MeshFacet<D>>> part(chunks);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t k) {
    auto& out = part[k];
    for (std::size_t c = k * kChunk; c < std::min(mesh.cells.size(), (k + 1) * kChunk); ++c) {
      if (!use[c]) continue;
      const std::int32_t l = mesh.labels[c];
      for (int f = 0; f <= D; ++f) {
        const std::int32_t n = nb[c * (D + 1) + f];
        const std::int32_t ln = n >= 0 && use[static_cast<std::size_t>(n)] ? mesh.labels[static_cast<std::size_t>(n)] : background;
        if (ln == l) continue;
        MeshFacet<D> m{l, ln, {}};
        for (int j = 0; j < D; ++j) m.v[j] = mesh.cells[c][kOutwardFacets<D>[f][j]];
        out.push_back(m);
      }
    }
  });
  std::size_t total = 0;
  for (const auto& p : part) total += p.size();
  std::vector<MeshFacet<D>> out;
  out.reserve(total);
  for (auto& p : part) out.insert(out.end(), p.begin(), p.end()), p = {};
  return out;
}

template std::vector<Label> grid_labels(const IsoGrid<2>&);
template std::vector<Label> grid_labels(const IsoGrid<3>&);
template std::vector<ImageFace<2>> image_faces(const IsoGrid<2>&, const std::vector<Label>&, Label);
template std::vector<ImageFace<3>> image_faces(const IsoGrid<3>&, const std::vector<Label>&, Label);
template std::vector<MeshFacet<2>> mesh_boundary_facets(const Mesh<2>&, const std::vector<std::int32_t>&,
                                                        const std::vector<char>&, std::int32_t);
template std::vector<MeshFacet<3>> mesh_boundary_facets(const Mesh<3>&, const std::vector<std::int32_t>&,
                                                        const std::vector<char>&, std::int32_t);

}  // namespace hord::detail
