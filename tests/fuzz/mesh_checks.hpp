// Reading a mesh from memory (the reader plus read_mesh's common checks) and
// the properties every mesh read successfully must have.
#pragma once
#include <cmath>
#include <variant>

#include "fuzz_common.hpp"
#include "hord/error.hpp"
#include "hord/mesh_io.hpp"
#include "io/mesh_io_impl.hpp"

namespace hord::fuzz {

template <int D>
void require_sane_mesh(const Mesh<D>& m) {
  require(m.labels.size() == m.cells.size(), "labels and cells differ in number");
  for (const auto& p : m.points)
    for (double x : p) require(std::isfinite(x), "non-finite point");
  const auto n = static_cast<std::int64_t>(m.points.size());
  for (const auto& c : m.cells)
    for (auto v : c) require(v >= 0 && v < n, "cell refers to a missing point");
}

// The first byte sets the read options, the rest is the file.
inline void read_mesh_input(const std::uint8_t* data, std::size_t size, MeshFormat format, const char* path) {
  if (size < 1) return;
  static const char* const kArrays[] = {"", "", "", "", "material", "gmsh:geometrical", "medit:ref", "Label"};
  MeshReadOptions o;
  o.label_array = kArrays[data[0] & 7];
  o.allow_2d = (data[0] & 8) == 0;
  const std::string_view file(reinterpret_cast<const char*>(data + 1), size - 1);
  MeshReadInfo info;
  const Result<AnyMesh> r = catch_failure(path, [&] { return io::read_mesh_bytes(file, format, o, &info); });
  if (!r) {
    require_error_names_file(r.error(), path);
    return;
  }
  std::visit([](const auto& m) { require_sane_mesh(m); }, r.value());
}

}  // namespace hord::fuzz
