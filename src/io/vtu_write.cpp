// VTK XML UnstructuredGrid writer: binary, appended raw data with UInt64
// headers. Every array is written whole (or in large converted blocks), never
// formatted per element, so multi-gigabyte meshes are written at disk speed.
#include <bit>

#include "io/mesh_io_impl.hpp"
#include "io/text_scan.hpp"

namespace hord::io {

static_assert(std::endian::native == std::endian::little, "the binary writers assume a little-endian host");
static_assert(sizeof(Vec<3>) == 3 * sizeof(double), "Vec<3> must be three packed doubles");

namespace {

constexpr std::uint8_t kVtkLine = 3, kVtkTriangle = 5, kVtkTetra = 10;

struct CellArray {
  const char* name;
  const std::vector<std::int32_t>* values;
};

// points: K-vertex cells; remap (optional) renumbers point indices (surfaces
// keep only used points: point_ids[new] = old).
template <int D, std::size_t K>
void write_vtu_file(const std::string& path, const std::vector<Vec<D>>& points,
                    const std::vector<std::int32_t>* point_ids, const std::vector<std::array<std::int32_t, K>>& cells,
                    const std::vector<std::int32_t>* remap, std::uint8_t vtk_type, const std::vector<CellArray>& arrays) {
  const std::size_t np = point_ids ? point_ids->size() : points.size();
  const std::size_t nc = cells.size();
  const std::uint64_t point_bytes = std::uint64_t(np) * 3 * sizeof(double);
  const std::uint64_t conn_bytes = std::uint64_t(nc) * K * sizeof(std::int64_t);
  const std::uint64_t offs_bytes = std::uint64_t(nc) * sizeof(std::int64_t);
  const std::uint64_t type_bytes = std::uint64_t(nc);
  const std::uint64_t label_bytes = std::uint64_t(nc) * sizeof(std::int32_t);

  std::uint64_t offset = 0;
  auto next = [&](std::uint64_t bytes) {
    const std::uint64_t at = offset;
    offset += sizeof(std::uint64_t) + bytes;
    return at;
  };
  fmt::memory_buffer x;
  auto o = std::back_inserter(x);
  fmt::format_to(o,
                 "<?xml version=\"1.0\"?>\n"
                 "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
                 "header_type=\"UInt64\">\n"
                 "  <UnstructuredGrid>\n"
                 "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n"
                 "      <Points>\n"
                 "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" "
                 "offset=\"{}\"/>\n"
                 "      </Points>\n"
                 "      <Cells>\n",
                 np, nc, next(point_bytes));
  fmt::format_to(o, "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"{}\"/>\n",
                 next(conn_bytes));
  fmt::format_to(o, "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{}\"/>\n",
                 next(offs_bytes));
  fmt::format_to(o, "        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{}\"/>\n",
                 next(type_bytes));
  fmt::format_to(o, "      </Cells>\n      <CellData Scalars=\"{}\">\n", arrays.empty() ? "" : arrays[0].name);
  for (const auto& a : arrays)
    fmt::format_to(o, "        <DataArray type=\"Int32\" Name=\"{}\" format=\"appended\" offset=\"{}\"/>\n", a.name,
                   next(label_bytes));
  fmt::format_to(o,
                 "      </CellData>\n"
                 "    </Piece>\n"
                 "  </UnstructuredGrid>\n"
                 "  <AppendedData encoding=\"raw\">\n"
                 "   _");

  OutFile f(path);
  f.write(x.data(), x.size());
  auto header = [&](std::uint64_t bytes) { f.write(&bytes, sizeof bytes); };

  header(point_bytes);
  if (D == 3 && !point_ids) {
    f.write(points.data(), point_bytes);  // already xyz doubles
  } else {
    write_converted<double>(f, np * 3, [&](std::size_t i) {
      const std::size_t p = point_ids ? static_cast<std::size_t>((*point_ids)[i / 3]) : i / 3;
      const std::size_t a = i % 3;
      return a < static_cast<std::size_t>(D) ? points[p][a] : 0.0;
    });
  }
  header(conn_bytes);
  write_converted<std::int64_t>(f, nc * K, [&](std::size_t i) {
    const std::int32_t v = cells[i / K][i % K];
    return static_cast<std::int64_t>(remap ? (*remap)[static_cast<std::size_t>(v)] : v);
  });
  header(offs_bytes);
  write_converted<std::int64_t>(f, nc, [&](std::size_t i) { return static_cast<std::int64_t>((i + 1) * K); });
  header(type_bytes);
  write_converted<std::uint8_t>(f, nc, [&](std::size_t) { return vtk_type; });
  for (const auto& a : arrays) {
    header(label_bytes);
    f.write(a.values->data(), label_bytes);
  }
  f.print("\n  </AppendedData>\n</VTKFile>\n");
  f.close();
}

}  // namespace

template <int D>
void write_vtu(const Mesh<D>& mesh, const std::string& path) {
  write_vtu_file<D, D + 1>(path, mesh.points, nullptr, mesh.cells, nullptr, D == 3 ? kVtkTetra : kVtkTriangle,
                           {{"material", &mesh.labels}});
}

template <int D>
void write_vtu(const InterfaceMesh<D>& s, const std::string& path) {
  std::size_t used = 0;
  const std::vector<std::int32_t> remap = used_points(s.points.size(), s.facets, &used);
  std::vector<std::int32_t> ids(used);
  for (std::size_t i = 0; i < remap.size(); ++i)
    if (remap[i] >= 0) ids[static_cast<std::size_t>(remap[i])] = static_cast<std::int32_t>(i);
  std::vector<std::int32_t> a(s.sides.size()), b(s.sides.size());
  for (std::size_t i = 0; i < s.sides.size(); ++i) a[i] = s.sides[i][0], b[i] = s.sides[i][1];
  write_vtu_file<D, D>(path, s.points, &ids, s.facets, &remap, D == 3 ? kVtkTriangle : kVtkLine,
                       {{"label_a", &a}, {"label_b", &b}});
}

template <int D>
void write_vtu_facets(const Mesh<D>& mesh, const FacetTags<D>& ft, const std::string& path) {
  std::vector<std::int32_t> a(ft.sides.size()), b(ft.sides.size());
  for (std::size_t i = 0; i < ft.sides.size(); ++i) a[i] = ft.sides[i][0], b[i] = ft.sides[i][1];
  write_vtu_file<D, D>(path, mesh.points, nullptr, ft.facets, nullptr, D == 3 ? kVtkTriangle : kVtkLine,
                       {{"facet_tag", &ft.tags}, {"material_a", &a}, {"material_b", &b}});
}

template <int D>
void write_vtu_boxes(const std::vector<Vec<D>>& points, const std::vector<std::array<std::int32_t, 1 << D>>& cells,
                     const std::vector<std::pair<std::string, std::vector<std::int32_t>>>& arrays,
                     const std::string& path) {
  std::vector<CellArray> a;
  for (const auto& [name, values] : arrays) a.push_back({name.c_str(), &values});
  // VTK_VOXEL (11) / VTK_PIXEL (8): corners in binary order x fastest.
  write_vtu_file<D, (1u << D)>(path, points, nullptr, cells, nullptr, D == 3 ? 11 : 8, a);
}

template void write_vtu_boxes<2>(const std::vector<Vec<2>>&, const std::vector<std::array<std::int32_t, 4>>&,
                                 const std::vector<std::pair<std::string, std::vector<std::int32_t>>>&, const std::string&);
template void write_vtu_boxes<3>(const std::vector<Vec<3>>&, const std::vector<std::array<std::int32_t, 8>>&,
                                 const std::vector<std::pair<std::string, std::vector<std::int32_t>>>&, const std::string&);
template void write_vtu_facets<2>(const Mesh<2>&, const FacetTags<2>&, const std::string&);
template void write_vtu_facets<3>(const Mesh<3>&, const FacetTags<3>&, const std::string&);
template void write_vtu<2>(const Mesh<2>&, const std::string&);
template void write_vtu<3>(const Mesh<3>&, const std::string&);
template void write_vtu<2>(const InterfaceMesh<2>&, const std::string&);
template void write_vtu<3>(const InterfaceMesh<3>&, const std::string&);

}  // namespace hord::io
