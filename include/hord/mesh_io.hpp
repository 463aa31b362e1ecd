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
// All writers write world coordinates (full double precision in every format
// but STL, which is float32), validate the mesh first (an index out of range
// or a labels/cells size mismatch is an error, not a crash), and create each
// file atomically (temporary name, then rename), so a failed write never
// leaves a partial file. Errors are one line: "PATH: problem".
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>

#include "hord/error.hpp"
#include "hord/mesh.hpp"

namespace hord {

enum class MeshFormat { Vtu, Msh, Medit, Abaqus, Stl, Obj, Ply };

// Format from the file extension (case-insensitive); error for unknown ones.
Result<MeshFormat> mesh_format_from_path(const std::string& path);
const char* format_name(MeshFormat f);

struct MeshWriteOptions {
  int msh_version = 41;             // 41 or 22
  bool msh_binary = false;
  bool split_interfaces = false;    // .stl/.obj/.ply: one file per interface, PATH_stem_A_B.ext
  std::int32_t outside_label = 0;   // label of the unmeshed outside for interfaces
};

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
