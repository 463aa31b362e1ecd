// Mesh file formats.
//
// Volume meshes (tetrahedra in 3D, triangles in 2D) with a material label per cell:
//   .vtu   VTK XML unstructured grid, binary (appended raw, UInt64 headers),
//          cell array "material" (Int32); 2D points get z = 0
//   .msh   Gmsh 4.1 (default) or 2.2, ASCII or binary; physical group = label
//          (see "Gmsh physical tags" below)
//   .mesh  Medit ASCII, reference = label
//   .inp   Abaqus, one element set per label: ELSET=MAT<label> (MATm<-label> for
//          negative labels), C3D4 tetrahedra or CPS3 triangles
//   .xdmf  XDMF 3 + HDF5 (OUT.h5), the dolfinx layout (see "XDMF" below);
//          write only
// Interface surfaces (one label pair per facet) of a volume mesh:
//   .stl   binary STL (float32), all interfaces in one file; the 16-bit
//          attribute word of a triangle is the index of its label pair among
//          the pairs sorted ascending (pair (a, b) with a < b, as in
//          InterfaceMesh::sides); 0 in split files; more than 65536 pairs in
//          one file is an error
//   .obj   Wavefront OBJ, one group per interface ("g interface_A_B")
//   .ply   binary little-endian PLY, double vertices, face properties
//          "int label_a" and "int label_b"
//   .vtu   (write_interfaces only) cell arrays "label_a" and "label_b"
// write_mesh of a 3D mesh to .stl/.obj/.ply writes extract_interfaces(mesh,
// outside_label). For a 2D mesh, .stl/.obj/.ply hold its triangles instead,
// grouped per material ("g material_L", PLY face property "int material", STL
// attribute = index of the material among the sorted labels). 2D interfaces
// (segments) are written as .obj "l" lines or a PLY "edge" element (vertex1,
// vertex2, label_a, label_b); STL cannot hold segments (error).
// Surface files (and the interface .vtu) hold only the points their facets use,
// in the original point order. .stl/.obj/.ply list the facets grouped by label
// pair (or material), groups in sorted order, each keeping the original facet
// order. With split_interfaces there is one file per group next to PATH, named
// STEM_A_B.EXT (STEM_L.EXT for materials): out.stl -> out_1_2.stl, out_1_3.stl.
//
// Gmsh physical tags must be positive, so a label L >= 1 is physical tag L,
// while labels <= 0 get the tags max(label) + 1, + 2, ... in ascending order.
// Every physical group is named "material_<label>" in $PhysicalNames, and the
// reader maps a physical group named "material_<integer>" back to that integer,
// so any label survives a round trip. In 4.1 there is one entity (volume in
// 3D, surface in 2D) per label, with the physical tag as both its entity tag
// and its physical tag; in 2.2 both element tags are the physical tag.
//
// Facet tags (MeshWriteOptions::write_facets; `hord mesh` writes them unless
// --no-facets): every boundary facet of the volume mesh (triangle in 3D,
// segment in 2D) once, tagged by the unordered pair of materials on its two
// sides, the outside of the mesh counting as the material outside_label (the
// background). A facet is a boundary facet when its two sides differ, or when
// it lies on the hull of the mesh (then one side is the outside). Pairs are
// (a, b) with a <= b; tag t = 1, 2, ... numbers the pairs that occur, sorted
// ascending by (a, b) (so with background 0 and positive labels the
// boundary_A tags come first, by A). Names (facet_tag_name): "boundary_A" when
// one side is the background and the other A (also A == background, for hull
// facets of background cells kept with --keep-background),
// "interface_A_B" (A < B) otherwise. Orientation: a boundary facet's normal
// points out of its material into the background, an interface facet's from
// A into B (A < B) (normals as in InterfaceMesh). In each format:
//   .msh 4.1  one entity of dimension D-1 per tag (entity tag = physical tag =
//             facet tag), named by facet_tag_name in $PhysicalNames; the volume
//             entity of label L lists, as its bounding entities, the facet
//             entities of the pairs containing L (+tag when the facet normals
//             point out of L, -tag otherwise). Nodes on tagged facets are
//             written in the block of the first facet entity using them.
//             Facet elements (triangles / lines) follow the cells, element tag =
//             number of cells + 1 + index of the facet (in tag order).
//   .msh 2.2  the same facet elements with both element tags = facet tag.
//   .mesh     Triangles (3D) or Edges (2D) with reference = facet tag.
//   .vtu      a second file OUT_facets.vtu next to OUT.vtu: all the points of
//             OUT.vtu (same indices), the facets as triangles / lines with cell
//             arrays "facet_tag", "material_a" (the side the normal points away
//             from) and "material_b" (the side it points into).
//   .xdmf     the grid "facet_tags" (see below).
//   .inp, surface formats: no facet tags.
//
// XDMF (.xdmf + HDF5 OUT.h5 next to it, in the layout dolfinx's XDMFFile
// reads): three Uniform grids in one Domain, each with its own Geometry
// (dataset /Mesh/mesh/geometry, float64, N x 3 in 3D or N x 2 in 2D, "XYZ" /
// "XY") so that readers of single grids (meshio, ParaView) can open any:
//   "mesh"        Tetrahedron / Triangle topology /Mesh/mesh/topology (int64)
//   "cell_tags"   the same topology, cell Attribute "cell_tags" =
//                 /MeshTags/cell_tags/Values (int32) = the material labels
//   "facet_tags"  (with write_facets) Triangle / Polyline topology
//                 /MeshTags/facet_tags/topology (int64, indices of the mesh
//                 points), cell Attribute "facet_tags" =
//                 /MeshTags/facet_tags/Values (int32) = the facet tags.
// dolfinx: read_mesh(name="mesh"), read_meshtags(mesh, name="cell_tags"),
// and after mesh.topology.create_connectivity(tdim - 1, tdim),
// read_meshtags(mesh, name="facet_tags").
//
// All writers write world coordinates (full double precision in every format
// but STL, which is float32), validate the mesh first (an index out of range
// or a labels/cells size mismatch is an error, not a crash), and create each
// file atomically (temporary name, then rename), so a failed write never
// leaves a partial file. Errors are one line: "PATH: problem".
#pragma once
#include <cstddef>
#include <cstdint>
#include <array>
#include <string>
#include <variant>
#include <vector>

#include "hord/error.hpp"
#include "hord/mesh.hpp"

namespace hord {

enum class MeshFormat { Vtu, Msh, Medit, Abaqus, Stl, Obj, Ply, Xdmf };

// Format from the file extension (case-insensitive); error for unknown ones.
Result<MeshFormat> mesh_format_from_path(const std::string& path);
const char* format_name(MeshFormat f);

struct MeshWriteOptions {
  int msh_version = 41;             // 41 or 22
  bool msh_binary = false;
  bool split_interfaces = false;    // .stl/.obj/.ply: one file per interface, PATH_stem_A_B.ext
  std::int32_t outside_label = 0;   // label of the unmeshed outside for interfaces and facet tags
  bool write_facets = false;        // facet tags (see above) in .msh .mesh .vtu .xdmf
};

// The tagged boundary facets of a volume mesh (see "Facet tags" above).
template <int D>
struct FacetTags {
  std::int32_t background = 0;
  std::vector<std::array<std::int32_t, 2>> pairs;    // tag t is pairs[t - 1]; a <= b; ascending
  std::vector<std::size_t> begin;                    // facets of tag t: [begin[t - 1], begin[t])
  std::vector<std::array<std::int32_t, D>> facets;   // mesh point indices, grouped by tag
  std::vector<std::int32_t> tags;                    // per facet, 1-based
  std::vector<std::array<std::int32_t, 2>> sides;    // per facet: normal points from sides[0] into sides[1]
};

// Facet tags of `mesh`, the outside being `background`. Facets of a tag keep
// the order of their cells (cell index, then local facet). Throws Failure on
// a facet shared by three or more cells.
template <int D>
FacetTags<D> facet_tags(const Mesh<D>& mesh, std::int32_t background);

// "boundary_A" or "interface_A_B" (see above).
std::string facet_tag_name(const std::array<std::int32_t, 2>& pair, std::int32_t background);

// OUT.vtu -> OUT_facets.vtu; OUT.xdmf -> OUT.h5 (the second file of a format).
std::string facets_vtu_path(const std::string& vtu_path);
std::string xdmf_h5_path(const std::string& xdmf_path);

template <int D>
Result<void> write_mesh(const Mesh<D>& mesh, const std::string& path, const MeshWriteOptions& options = {});

// Writes an interface mesh (.stl, .obj, .ply, .vtu with cell arrays label_a/label_b).
template <int D>
Result<void> write_interfaces(const InterfaceMesh<D>& surface, const std::string& path,
                              const MeshWriteOptions& options = {});

using AnyMesh = std::variant<Mesh<2>, Mesh<3>>;

struct MeshReadOptions {
  // Where the material label comes from.
  //   .vtu: the cell array of that name. Empty: the first present of
  //         "material", "MaterialIds", "medit:ref", "gmsh:physical",
  //         "CellEntityIds", "Label", "label"; a mesh without any is all label 1.
  //   .msh: "gmsh:physical" (default: the physical tag, mapped through
  //         "material_<label>" names) or "gmsh:geometrical" (the entity tag).
  //   .mesh: "medit:ref" (default, the only one).
  // A name the file does not have is an error.
  std::string label_array;
  // Treat a mesh with only triangles (no tetrahedra) whose z is 0 as 2D.
  bool allow_2d = true;
};

// Reads .vtu (ASCII, base64 binary, appended raw/base64, zlib-compressed,
// UInt32 or UInt64 headers), .msh (2.2 and 4.1, ASCII and binary) and .mesh
// (Medit ASCII). 3D if the file holds tetrahedra (other cell types, triangles
// included, are ignored and counted in `ignored_cells`), otherwise 2D from its
// triangles, which requires every z to be 0 ("surface mesh, not a volume mesh"
// otherwise). Points keep the file's order (Gmsh: ascending node tag), so
// unused points stay; cells keep the file's order (Gmsh: ascending element
// tag). Indices are checked; a corrupt, truncated or inconsistent file is an
// error naming the file (and the line or section), never a crash, and counts
// are checked against the file size before anything is allocated.
struct MeshReadInfo {
  std::size_t ignored_cells = 0;
  std::string label_source;  // which array or tag the labels came from
  std::string format;        // what was read, e.g. "vtu appended base64 zlib", "msh 4.1 binary"
};
Result<AnyMesh> read_mesh(const std::string& path, const MeshReadOptions& options = {},
                          MeshReadInfo* info = nullptr);

}  // namespace hord
