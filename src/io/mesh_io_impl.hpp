// Internal interface between the mesh format dispatcher (mesh_format.cpp) and
// the per-format readers and writers. Everything here throws Failure; the
// public functions in mesh_io.hpp turn that into a Result naming the file.
#pragma once
#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "hord/atomic_file.hpp"
#include "hord/mesh.hpp"
#include "hord/mesh_io.hpp"

namespace hord::io {

// What a reader found, before read_mesh decides between Mesh<3> and Mesh<2>.
struct RawMesh {
  std::vector<Vec<3>> points;  // z = 0 for 2D files
  std::vector<std::array<std::int32_t, 4>> tets;
  std::vector<std::int32_t> tet_labels;
  std::vector<std::array<std::int32_t, 3>> tris;
  std::vector<std::int32_t> tri_labels;
  std::size_t ignored = 0;   // cells of other types
  std::string label_source;  // as in MeshReadInfo
  std::string format;        // e.g. "msh 4.1 binary"
};

RawMesh read_vtu(std::string_view file, const MeshReadOptions& options);
RawMesh read_msh(std::string_view file, const MeshReadOptions& options);
RawMesh read_medit(std::string_view file, const MeshReadOptions& options);
// read_mesh on a file already in memory (.vtu, .msh or .mesh content): the
// reader, then the common checks. Throws Failure (without the path). Also the
// entry point of the fuzz harnesses (tests/fuzz/).
AnyMesh read_mesh_bytes(std::string_view data, MeshFormat format, const MeshReadOptions& options,
                        MeshReadInfo* info);

// Writers, called by write_atomically with the temporary path.
template <int D>
void write_vtu(const Mesh<D>& mesh, const std::string& path);
// Axis-aligned boxes (octree leaves) as VTK_VOXEL (3D) / VTK_PIXEL (2D) cells.
template <int D>
void write_vtu_boxes(const std::vector<Vec<D>>& points, const std::vector<std::array<std::int32_t, 1 << D>>& cells,
                     const std::vector<std::pair<std::string, std::vector<std::int32_t>>>& arrays,
                     const std::string& path);
template <int D>
void write_vtu(const InterfaceMesh<D>& surface, const std::string& path);
// `facets` (may be null): facet tags to write with the mesh.
template <int D>
void write_msh(const Mesh<D>& mesh, const FacetTags<D>* facets, const std::string& path,
               const MeshWriteOptions& options);
template <int D>
void write_medit(const Mesh<D>& mesh, const FacetTags<D>* facets, const std::string& path);
// The facet file of a .vtu (facets_vtu_path): all mesh points, facets with
// cell arrays facet_tag, material_a, material_b.
template <int D>
void write_vtu_facets(const Mesh<D>& mesh, const FacetTags<D>& facets, const std::string& path);
// XDMF text (h5_name: the HDF5 file name as the XDMF refers to it) and its HDF5 file.
template <int D>
void write_xdmf_text(const Mesh<D>& mesh, const FacetTags<D>* facets, const std::string& h5_name,
                     const std::string& path);
template <int D>
void write_xdmf_h5(const Mesh<D>& mesh, const FacetTags<D>* facets, const std::string& path);
template <int D>
void write_abaqus(const Mesh<D>& mesh, const std::string& path);

// Surface formats (.stl .obj .ply); these create their file(s) atomically
// themselves, since split_interfaces makes several.
template <int D>
Result<void> write_interface_surface(const InterfaceMesh<D>& surface, const std::string& path, MeshFormat format,
                                     const MeshWriteOptions& options);
// The triangles of a 2D mesh, grouped per material.
Result<void> write_material_surface(const Mesh<2>& mesh, const std::string& path, MeshFormat format,
                                    const MeshWriteOptions& options);

// Cells grouped by label: labels ascending, cells of labels[k] are
// order[begin[k] .. begin[k+1]) in their original order.
struct LabelBlocks {
  std::vector<std::int32_t> labels;
  std::vector<std::size_t> begin;
  std::vector<std::int32_t> order;
};
LabelBlocks group_by_label(const std::vector<std::int32_t>& labels);

// Writes n values produced by get(i) as raw T, converting in blocks so that a
// big array needs neither a full-size copy nor per-element writes.
template <class T, class Get>
void write_converted(OutFile& file, std::size_t n, Get&& get) {
  constexpr std::size_t kBlock = std::size_t(1) << 16;
  std::vector<T> buf(n < kBlock ? n : kBlock);
  for (std::size_t b = 0; b < n; b += kBlock) {
    const std::size_t m = n - b < kBlock ? n - b : kBlock;
    for (std::size_t i = 0; i < m; ++i) buf[i] = get(b + i);
    file.write(buf.data(), m * sizeof(T));
  }
}

// Points used by `facets`, keeping their order: remap[old] = new index or -1.
// Surface files store only these.
template <std::size_t K>
std::vector<std::int32_t> used_points(std::size_t num_points, const std::vector<std::array<std::int32_t, K>>& facets,
                                      std::size_t* num_used) {
  std::vector<std::int32_t> remap(num_points, -1);
  for (const auto& f : facets)
    for (const std::int32_t v : f) remap[static_cast<std::size_t>(v)] = 0;
  std::int32_t n = 0;
  for (auto& r : remap)
    if (r == 0) r = n++;
  *num_used = static_cast<std::size_t>(n);
  return remap;
}

}  // namespace hord::io
