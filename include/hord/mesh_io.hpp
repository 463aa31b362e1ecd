// Mesh file formats.
//
// Volume meshes (tetrahedra in 3D, triangles in 2D) with a material label per cell:
//   .vtu   VTK XML unstructured grid, binary (appended raw), cell array "material"
//   .msh   Gmsh 4.1 (default) or 2.2, physical group = label
//   .mesh  Medit, reference = label
//   .inp   Abaqus, one element set per label (ELSET=MAT<label>)
// Interface surfaces of a volume mesh (one label pair per facet):
//   .stl   binary STL, all interfaces in one file (attribute word = interface index)
//          or one file per interface with split_interfaces
//   .obj   Wavefront OBJ, one group per interface ("g interface_A_B")
//   .ply   binary PLY with face properties "label_a" and "label_b"
// For D = 2, .obj and .ply hold the triangles themselves with a "material" property.
//
// All writers write world coordinates and create the file atomically (temporary
// name, then rename), so a failed write never leaves a partial file.
#pragma once
#include <optional>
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
  // Cell array holding the material label. Empty: try, in order, "material",
  // "MaterialIds", "medit:ref", "gmsh:physical", "CellEntityIds", "Label", "label";
  // a mesh without any becomes all label 1.
  std::string label_array;
  // Treat a mesh with only triangles (no tetrahedra) whose z is 0 as 2D.
  bool allow_2d = true;
};

// Reads .vtu (ASCII, base64 binary, appended raw/base64, zlib-compressed), .msh
// (2.2 and 4.1, ASCII and binary) and .mesh (Medit ASCII). 3D if the file holds
// tetrahedra (other cell types are ignored and counted in `ignored_cells`),
// otherwise 2D from its triangles.
struct MeshReadInfo {
  std::size_t ignored_cells = 0;
  std::string label_source;  // which array or tag the labels came from
};
Result<AnyMesh> read_mesh(const std::string& path, const MeshReadOptions& options = {},
                          MeshReadInfo* info = nullptr);

}  // namespace hord
