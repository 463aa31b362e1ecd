// Mesh file formats: write -> read round trips (exact), the Gmsh label
// mapping, hand-written files with the awkward features of real ones (sparse
// node tags, entities without physical groups, comments, compressed VTK),
// atomic file creation, and reader robustness on broken input.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <fmt/format.h>

#include "hord/mesh_io.hpp"
#include "support/paths.hpp"
#include "support/voxel_mesher.hpp"

namespace fs = std::filesystem;
using namespace hord;
using hord::test::tmp_path;

namespace {

// Three materials (one of them a big label) in a rotated anisotropic frame,
// with a hole, plus awkward coordinates on a few points.
Mesh<3> mesh3(int n = 4) {
  Image3 im;
  im.dims = {n, n - 1, n - 2};
  im.frame.origin = {0.1, -1e-3, 12345.678901234567};
  im.frame.spacing = {0.1, 0.7, 1.0 / 3.0};
  const double a = 0.3, c = std::cos(a), s = std::sin(a);
  im.frame.direction = {c, -s, 0, s, c, 0, 0, 0, 1};
  im.labels.resize(static_cast<std::size_t>(im.size()));
  for (std::int64_t k = 0; k < im.size(); ++k) im.labels[static_cast<std::size_t>(k)] = static_cast<Label>(k % 3 == 0 ? 1 : (k % 3 == 1 ? 7 : 65535));
  im.labels[0] = 0;
  Mesh<3> m = test::voxel_mesh(im);
  m.frame.reset();  // readers do not restore it
  m.points[0] = {1e-310, -0.0, 1e300};  // subnormal, negative zero, huge
  m.points[1][0] = 0.1 + 0.2;
  return m;
}

Mesh<2> mesh2(int n = 5) {
  Image2 im;
  im.dims = {n, n + 1};
  im.frame.origin = {-0.3, 1e-7};
  im.frame.spacing = {0.1, 1.0 / 7.0};
  im.labels.resize(static_cast<std::size_t>(im.size()));
  for (std::int64_t k = 0; k < im.size(); ++k) im.labels[static_cast<std::size_t>(k)] = static_cast<Label>(1 + k % 4);
  Mesh<2> m = test::voxel_mesh(im);
  m.frame.reset();
  m.points[2][1] = 0.1 + 0.2;
  return m;
}

template <int D>
void expect_same(const Mesh<D>& want, const Result<AnyMesh>& got, const std::string& what) {
  ASSERT_TRUE(got.ok()) << what << ": " << got.error();
  ASSERT_TRUE(std::holds_alternative<Mesh<D>>(*got)) << what << ": wrong dimension";
  const auto& m = std::get<Mesh<D>>(*got);
  ASSERT_EQ(m.points.size(), want.points.size()) << what;
  ASSERT_EQ(m.cells.size(), want.cells.size()) << what;
  for (std::size_t i = 0; i < m.points.size(); ++i)
    for (int a = 0; a < D; ++a)  // bitwise, so -0.0 and subnormals count too
      ASSERT_EQ(std::signbit(m.points[i][a]), std::signbit(want.points[i][a])) << what << " point " << i;
  EXPECT_TRUE(m.points == want.points) << what << ": coordinates differ";
  EXPECT_TRUE(m.cells == want.cells) << what << ": cells differ";
  EXPECT_TRUE(m.labels == want.labels) << what << ": labels differ";
}

struct Variant {
  std::string name, ext;
  MeshWriteOptions options;
};

std::vector<Variant> readable_variants() {
  std::vector<Variant> v;
  v.push_back({"vtu", ".vtu", {}});
  for (int version : {41, 22})
    for (bool binary : {false, true}) {
      MeshWriteOptions o;
      o.msh_version = version;
      o.msh_binary = binary;
      v.push_back({"msh" + std::to_string(version) + (binary ? "b" : ""), ".msh", o});
    }
  v.push_back({"medit", ".mesh", {}});
  return v;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const std::string& path, const std::string& data) {
  std::ofstream out(path, std::ios::binary);
  out << data;
}

// Checks that reading `path` fails with a one-line message naming it.
void expect_read_error(const std::string& path, const std::string& must_contain = {}) {
  const auto r = read_mesh(path);
  ASSERT_FALSE(r.ok()) << path << " was read, but should be an error";
  EXPECT_NE(r.error().find(path), std::string::npos) << r.error();
  EXPECT_EQ(r.error().find('\n'), std::string::npos) << r.error();
  if (!must_contain.empty()) {
    EXPECT_NE(r.error().find(must_contain), std::string::npos) << r.error();
  }
}

std::vector<std::string> dir_entries(const std::string& dir) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename().string());
  return v;
}

}  // namespace

// ---- round trips --------------------------------------------------------

TEST(MeshIo, RoundTrip3D) {
  const Mesh<3> m = mesh3();
  for (const auto& v : readable_variants()) {
    const std::string path = tmp_path("m3_" + v.name + v.ext);
    ASSERT_TRUE(write_mesh(m, path, v.options).ok()) << v.name;
    MeshReadInfo info;
    const auto r = read_mesh(path, {}, &info);
    expect_same<3>(m, r, v.name);
    EXPECT_EQ(info.ignored_cells, 0u) << v.name;
    EXPECT_FALSE(info.format.empty());
  }
}

TEST(MeshIo, RoundTrip2D) {
  const Mesh<2> m = mesh2();
  for (const auto& v : readable_variants()) {
    const std::string path = tmp_path("m2_" + v.name + v.ext);
    ASSERT_TRUE(write_mesh(m, path, v.options).ok()) << v.name;
    expect_same<2>(m, read_mesh(path), v.name);
  }
}

// Labels <= 0 cannot be Gmsh physical tags: they get tags above the largest
// label and are recovered through the "material_<label>" names.
TEST(MeshIo, NonPositiveLabelsSurviveEveryFormat) {
  Mesh<3> m = mesh3();
  for (auto& l : m.labels) l = l == 1 ? 0 : (l == 7 ? -3 : 2);
  for (const auto& v : readable_variants()) {
    const std::string path = tmp_path("neg_" + v.name + v.ext);
    ASSERT_TRUE(write_mesh(m, path, v.options).ok()) << v.name;
    MeshReadInfo info;
    expect_same<3>(m, read_mesh(path, {}, &info), v.name);
    if (v.ext == ".msh") {
      EXPECT_NE(info.label_source.find("material_"), std::string::npos) << info.label_source;
      // The physical tags themselves: -3 -> 3, 0 -> 4, 2 -> 2.
      MeshReadOptions geo;
      geo.label_array = "gmsh:geometrical";
      const auto g = read_mesh(path, geo);
      ASSERT_TRUE(g.ok()) << g.error();
      const auto& gm = std::get<Mesh<3>>(*g);
      for (std::size_t c = 0; c < m.labels.size(); ++c) {
        const int want = m.labels[c] == -3 ? 3 : (m.labels[c] == 0 ? 4 : 2);
        ASSERT_EQ(gm.labels[c], want) << v.name << " cell " << c;
      }
    }
  }
}

TEST(MeshIo, MshTextLayout) {
  Mesh<3> m = mesh3(3);
  const std::string p41 = tmp_path("layout41.msh");
  ASSERT_TRUE(write_mesh(m, p41).ok());
  const std::string t41 = slurp(p41);
  EXPECT_EQ(t41.rfind("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n", 0), 0u);
  EXPECT_NE(t41.find("3 1 \"material_1\""), std::string::npos);
  EXPECT_NE(t41.find("3 65535 \"material_65535\""), std::string::npos);
  EXPECT_NE(t41.find("$Entities\n0 0 0 3\n"), std::string::npos);
  MeshWriteOptions o;
  o.msh_version = 22;
  const std::string p22 = tmp_path("layout22.msh");
  ASSERT_TRUE(write_mesh(m, p22, o).ok());
  const std::string t22 = slurp(p22);
  EXPECT_EQ(t22.rfind("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n", 0), 0u);
  // "id type 2 physical elementary nodes..."
  const auto& c0 = m.cells[0];
  const std::string first = fmt::format("\n1 4 2 {0} {0} {1} {2} {3} {4}\n", m.labels[0], c0[0] + 1, c0[1] + 1,
                                        c0[2] + 1, c0[3] + 1);
  EXPECT_NE(t22.find(first), std::string::npos) << first;
}

TEST(MeshIo, EmptyMeshWritesValidFiles) {
  Mesh<3> m;
  m.points = {{0, 0, 0}, {1, 2, 3}};
  for (const auto& v : readable_variants()) {
    const std::string path = tmp_path("empty_" + v.name + v.ext);
    ASSERT_TRUE(write_mesh(m, path, v.options).ok()) << v.name;
    // No cells: the reader says so instead of inventing a mesh.
    expect_read_error(path, "no tetrahedra or triangles");
  }
}

// ---- hand-written files -------------------------------------------------

TEST(MeshIo, MshSparseUnorderedTagsAndEntityWithoutPhysical) {
  const std::string path = tmp_path("sparse41.msh");
  spit(path,
       "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
       "$Comments\nanything $Nodes here\n$EndComments\n"
       "$PhysicalNames\n1\n3 5 \"left part\"\n$EndPhysicalNames\n"
       "$Entities\n1 0 0 2\n"
       "9 0 0 0 0\n"
       "1 0 0 0 1 1 1 2 5 6 0\n"
       "2 0 0 0 1 1 1 0 0\n"
       "$EndEntities\n"
       "$Nodes\n3 5 3 3000\n"
       "0 9 0 1\n3000\n0.5 0.5 0.5\n"
       "3 1 1 2\n700\n3\n1 0 0 0.1 0.2 0.3\n0 1 0 0.4 0.5 0.6\n"
       "3 2 0 2\n42\n100\n0 0 1\n0 0 0\n"
       "$EndNodes\n"
       "$Elements\n3 3 10 30\n"
       "3 2 4 1\n30 100 700 3 42\n"
       "0 9 15 1\n20 3000\n"
       "3 1 4 1\n10 100 700 3 3000\n"
       "$EndElements\n");
  MeshReadInfo info;
  const auto r = read_mesh(path, {}, &info);
  ASSERT_TRUE(r.ok()) << r.error();
  const auto& m = std::get<Mesh<3>>(*r);
  // Points in ascending tag order: 3, 42, 100, 700, 3000.
  ASSERT_EQ(m.points.size(), 5u);
  EXPECT_EQ(m.points[0], (Vec<3>{0, 1, 0}));
  EXPECT_EQ(m.points[1], (Vec<3>{0, 0, 1}));
  EXPECT_EQ(m.points[2], (Vec<3>{0, 0, 0}));
  EXPECT_EQ(m.points[3], (Vec<3>{1, 0, 0}));
  EXPECT_EQ(m.points[4], (Vec<3>{0.5, 0.5, 0.5}));
  // Elements in ascending tag order: 10 (entity 1, physical 5), 30 (entity 2, none).
  ASSERT_EQ(m.cells.size(), 2u);
  EXPECT_EQ(m.cells[0], (std::array<std::int32_t, 4>{2, 3, 0, 4}));
  EXPECT_EQ(m.cells[1], (std::array<std::int32_t, 4>{2, 3, 0, 1}));
  EXPECT_EQ(m.labels, (std::vector<std::int32_t>{5, 2}));
  EXPECT_EQ(info.ignored_cells, 1u);  // the point element
  EXPECT_NE(info.label_source.find("entity tag"), std::string::npos) << info.label_source;
}

TEST(MeshIo, Msh22TagsAndNames) {
  const std::string path = tmp_path("tags22.msh");
  spit(path,
       "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"
       "$PhysicalNames\n2\n2 4 \"material_-7\"\n2 9 \"outer\"\n$EndPhysicalNames\n"
       "$Nodes\n4\n10 0 0 0\n20 1 0 0\n30 0 1 0\n40 1 1 0\n$EndNodes\n"
       "$Elements\n4\n"
       "5 2 2 9 1 20 40 30\n"
       "1 1 2 0 3 10 20\n"
       "3 2 2 4 2 10 20 30\n"
       "4 2 0 10 30 40\n"
       "$EndElements\n");
  MeshReadInfo info;
  const auto r = read_mesh(path, {}, &info);
  ASSERT_TRUE(r.ok()) << r.error();
  const auto& m = std::get<Mesh<2>>(*r);  // triangles with z = 0: 2D
  ASSERT_EQ(m.cells.size(), 3u);
  EXPECT_EQ(m.labels, (std::vector<std::int32_t>{-7, 1, 9}));  // tags 3, 4, 5
  EXPECT_EQ(m.cells[0], (std::array<std::int32_t, 3>{0, 1, 2}));
  EXPECT_EQ(info.ignored_cells, 1u);
}

TEST(MeshIo, MeditCommentsCaseAndExtraSections) {
  const std::string path = tmp_path("hand.mesh");
  spit(path,
       "# a comment\nMeshVersionFormatted 1\ndimension\n3\n"
       "VERTICES # four\n4\n0 0 0 1\n1 0 0 1\n0 1 0 2 # ref\n0 0 1 2\n"
       "Edges\n1\n1 2 0\n"
       "Triangles\n1\n1 2 3 4\n"
       "Corners 2 1 2\n"
       "tetrahedra\n1\n1 2 3 4 -5\n"
       "end\n");
  MeshReadInfo info;
  const auto r = read_mesh(path, {}, &info);
  ASSERT_TRUE(r.ok()) << r.error();
  const auto& m = std::get<Mesh<3>>(*r);
  EXPECT_EQ(m.points.size(), 4u);
  EXPECT_EQ(m.labels, (std::vector<std::int32_t>{-5}));
  EXPECT_EQ(m.cells[0], (std::array<std::int32_t, 4>{0, 1, 2, 3}));
  EXPECT_EQ(info.ignored_cells, 1u);  // the boundary triangle
  EXPECT_EQ(info.label_source, "medit:ref");
}

TEST(MeshIo, TrianglesOffThePlaneAreASurfaceNotA2DMesh) {
  const std::string path = tmp_path("surface.mesh");
  spit(path, "MeshVersionFormatted 2\nDimension 3\nVertices\n3\n0 0 0 0\n1 0 0 0\n0 1 0.5 0\nTriangles\n1\n1 2 3 1\nEnd\n");
  expect_read_error(path, "surface mesh, not a volume mesh");
  // The same triangle in the plane is a 2D mesh, unless 2D is not allowed.
  const std::string flat = tmp_path("flat.mesh");
  spit(flat, "MeshVersionFormatted 2\nDimension 3\nVertices\n3\n0 0 0 0\n1 0 0 0\n0 1 0 0\nTriangles\n1\n1 2 3 1\nEnd\n");
  const auto r = read_mesh(flat);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_TRUE(std::holds_alternative<Mesh<2>>(*r));
  MeshReadOptions no2d;
  no2d.allow_2d = false;
  EXPECT_FALSE(read_mesh(flat, no2d).ok());
}

namespace {
// An inline-binary VTU array: header and data encoded as two base64 streams
// (as VTK does for compressed data), or as one.
std::string b64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const auto v = (std::uint32_t(std::uint8_t(bytes[i])) << 16) | (std::uint32_t(std::uint8_t(bytes[i + 1])) << 8) |
                   std::uint8_t(bytes[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += k[(v >> s) & 63];
  }
  if (i < bytes.size()) {
    std::uint32_t v = std::uint32_t(std::uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= std::uint32_t(std::uint8_t(bytes[i + 1])) << 8;
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? k[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}
template <class T>
std::string raw_bytes(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}
// vtkZLibDataCompressor layout, UInt32 header, small blocks to get several.
std::string zlib_array(const std::string& data, std::uint32_t block) {
  std::vector<std::uint32_t> header;
  std::string blocks;
  const auto nb = static_cast<std::uint32_t>((data.size() + block - 1) / block);
  header.push_back(nb);
  header.push_back(block);
  header.push_back(static_cast<std::uint32_t>(data.size() % block));
  for (std::uint32_t b = 0; b < nb; ++b) {
    const std::string part = data.substr(std::size_t(b) * block, block);
    uLongf n = compressBound(static_cast<uLong>(part.size()));
    std::string out(n, '\0');
    compress2(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(part.data()),
              static_cast<uLong>(part.size()), 6);
    out.resize(n);
    header.push_back(static_cast<std::uint32_t>(n));
    blocks += out;
  }
  return b64(raw_bytes(header)) + b64(blocks);
}
// Uncompressed inline array: UInt32 byte count, then the data, one stream.
std::string plain_array(const std::string& data) {
  const std::vector<std::uint32_t> h = {static_cast<std::uint32_t>(data.size())};
  return b64(raw_bytes(h) + data);
}
std::string vtu_doc(const std::string& compressor, const std::string& points, const std::string& conn,
                    const std::string& offs, const std::string& types, const std::string& labels,
                    const std::string& fmt_points = "binary", std::size_t npoints = 5, std::size_t ncells = 3) {
  return "<?xml version=\"1.0\"?>\n<!-- hand made -->\n<VTKFile type='UnstructuredGrid' version=\"0.1\" "
         "byte_order=\"LittleEndian\"" +
         compressor + ">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"" + std::to_string(npoints) +
         "\" NumberOfCells=\"" + std::to_string(ncells) +
         "\">\n<PointData/>\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"" + fmt_points +
         "\">\n" + points +
         "\n<InformationKey name=\"L2_NORM_RANGE\"><Value index=\"0\">0</Value></InformationKey>\n</DataArray>\n"
         "</Points>\n<Cells>\n"
         "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"binary\">" + conn + "</DataArray>\n"
         "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">" + offs + "</DataArray>\n"
         "<DataArray type=\"UInt8\" Name=\"types\" format=\"binary\">" + types + "</DataArray>\n"
         "</Cells>\n<CellData>\n"
         "<DataArray type=\"Float32\" Name=\"CellEntityIds\" format=\"binary\">" + labels + "</DataArray>\n"
         "</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
}
const std::vector<double> kPts = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1.0 / 3.0};
const std::vector<std::int32_t> kConn = {0, 1, 2, 3, 1, 2, 3, 4, 0, 4};
const std::vector<std::uint8_t> kTypes = {10, 10, 3};
const std::vector<float> kLabels = {4, -2, 9};
}  // namespace

TEST(MeshIo, VtuInlineBase64AndZlib) {
  // Uncompressed: header and data in one base64 stream (VTK) or two (meshio
  // accepts both), and zlib-compressed with several blocks.
  const std::string one = vtu_doc("", plain_array(raw_bytes(kPts)), plain_array(raw_bytes(kConn)), "4 8 10",
                                  plain_array(raw_bytes(kTypes)), plain_array(raw_bytes(kLabels)));
  auto two_streams = [](const std::string& data) {
    const std::vector<std::uint32_t> h = {static_cast<std::uint32_t>(data.size())};
    return b64(raw_bytes(h)) + "\n   " + b64(data);
  };
  const std::string two = vtu_doc("", two_streams(raw_bytes(kPts)), two_streams(raw_bytes(kConn)), "4\n8\n10",
                                  two_streams(raw_bytes(kTypes)), two_streams(raw_bytes(kLabels)));
  const std::string z = vtu_doc(" compressor=\"vtkZLibDataCompressor\"", zlib_array(raw_bytes(kPts), 32),
                                zlib_array(raw_bytes(kConn), 16), "4 8 10", zlib_array(raw_bytes(kTypes), 2),
                                zlib_array(raw_bytes(kLabels), 8));
  // VTK's default: one block of 32768 bytes, mostly much bigger than the data.
  const std::string z1 = vtu_doc(" compressor=\"vtkZLibDataCompressor\"", zlib_array(raw_bytes(kPts), 32768),
                                 zlib_array(raw_bytes(kConn), 32768), "4 8 10", zlib_array(raw_bytes(kTypes), 32768),
                                 zlib_array(raw_bytes(kLabels), 32768));
  for (const auto& [name, doc] : {std::pair{"one", one}, {"two", two}, {"zlib", z}, {"zlib1", z1}}) {
    const std::string path = tmp_path(std::string("inline_") + name + ".vtu");
    spit(path, doc);
    MeshReadInfo info;
    const auto r = read_mesh(path, {}, &info);
    ASSERT_TRUE(r.ok()) << name << ": " << r.error();
    const auto& m = std::get<Mesh<3>>(*r);
    ASSERT_EQ(m.points.size(), 5u) << name;
    EXPECT_EQ(m.points[4][2], 1.0 / 3.0) << name;
    EXPECT_EQ(m.cells, (std::vector<std::array<std::int32_t, 4>>{{0, 1, 2, 3}, {1, 2, 3, 4}})) << name;
    EXPECT_EQ(m.labels, (std::vector<std::int32_t>{4, -2})) << name;
    EXPECT_EQ(info.ignored_cells, 1u) << name;  // the line
    EXPECT_EQ(info.label_source, "CellEntityIds") << name;
  }
  // A named label array that is not there is an error listing what is.
  MeshReadOptions o;
  o.label_array = "Region";
  const std::string path = tmp_path("inline_one.vtu");
  const auto r = read_mesh(path, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("CellEntityIds"), std::string::npos) << r.error();
}

TEST(MeshIo, VtuAsciiAndNoLabels) {
  std::string doc =
      "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"4\" NumberOfCells=\"1\">"
      "<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0 0 0 0.5"
      "</DataArray></Points><Cells>"
      "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2 3</DataArray>"
      "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">4</DataArray>"
      "<DataArray type=\"Int64\" Name=\"types\" format=\"ascii\">10</DataArray>"
      "</Cells></Piece></UnstructuredGrid></VTKFile>";
  const std::string path = tmp_path("ascii.vtu");
  spit(path, doc);
  MeshReadInfo info;
  const auto r = read_mesh(path, {}, &info);
  ASSERT_TRUE(r.ok()) << r.error();
  const auto& m = std::get<Mesh<3>>(*r);
  EXPECT_EQ(m.labels, (std::vector<std::int32_t>{1}));
  EXPECT_EQ(m.points[3][2], 0.5);
  EXPECT_NE(info.label_source.find("none"), std::string::npos);
}

// ---- writers: surfaces ------------------------------------------------------

TEST(MeshIo, SurfaceFormats3D) {
  const Mesh<3> m = mesh3();
  const InterfaceMesh<3> s = extract_interfaces(m, 0);
  std::vector<std::array<std::int32_t, 2>> pairs(s.sides);
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  ASSERT_GE(pairs.size(), 3u);

  const std::string stl = tmp_path("s.stl");
  ASSERT_TRUE(write_mesh(m, stl).ok());
  EXPECT_EQ(fs::file_size(stl), 84 + 50 * s.facets.size());
  const std::string bytes = slurp(stl);
  EXPECT_NE(bytes.substr(0, 5), "solid");  // or readers take it for ASCII
  std::uint16_t last_attr = 0;
  std::memcpy(&last_attr, bytes.data() + bytes.size() - 2, 2);
  EXPECT_EQ(last_attr, pairs.size() - 1);  // grouped in sorted pair order

  const std::string obj = tmp_path("s.obj");
  ASSERT_TRUE(write_mesh(m, obj).ok());
  const std::string text = slurp(obj);
  for (const auto& p : pairs) EXPECT_NE(text.find(fmt::format("\ng interface_{}_{}\n", p[0], p[1])), std::string::npos);

  const std::string ply = tmp_path("s.ply");
  ASSERT_TRUE(write_mesh(m, ply).ok());
  const std::string head = slurp(ply).substr(0, 400);
  EXPECT_NE(head.find(fmt::format("element face {}\n", s.facets.size())), std::string::npos);
  EXPECT_NE(head.find("property int label_a\nproperty int label_b\nend_header\n"), std::string::npos);

  // Split: one file per pair, named stem_A_B.ext.
  MeshWriteOptions split;
  split.split_interfaces = true;
  const std::string base = tmp_path("split.stl");
  ASSERT_TRUE(write_mesh(m, base, split).ok());
  EXPECT_FALSE(fs::exists(base));
  std::size_t total = 0;
  for (const auto& p : pairs) {
    const std::string f = base.substr(0, base.size() - 4) + fmt::format("_{}_{}.stl", p[0], p[1]);
    ASSERT_TRUE(fs::exists(f)) << f;
    total += (fs::file_size(f) - 84) / 50;
  }
  EXPECT_EQ(total, s.facets.size());

  // The interface VTU holds label_a / label_b.
  const std::string vtu = tmp_path("s.vtu");
  ASSERT_TRUE(write_interfaces(s, vtu).ok());
  const std::string vt = slurp(vtu);
  EXPECT_NE(vt.find("Name=\"label_a\""), std::string::npos);
  EXPECT_NE(vt.find("Name=\"label_b\""), std::string::npos);
}

TEST(MeshIo, SurfaceFormats2D) {
  const Mesh<2> m = mesh2();
  const InterfaceMesh<2> s = extract_interfaces(m, 0);
  // Segments: OBJ lines and a PLY edge element; STL is an error.
  const std::string obj = tmp_path("seg.obj");
  ASSERT_TRUE(write_interfaces(s, obj).ok());
  EXPECT_NE(slurp(obj).find("\nl "), std::string::npos);
  const std::string ply = tmp_path("seg.ply");
  ASSERT_TRUE(write_interfaces(s, ply).ok());
  EXPECT_NE(slurp(ply).find(fmt::format("element edge {}\n", s.facets.size())), std::string::npos);
  const std::string stl = tmp_path("seg.stl");
  const auto r = write_interfaces(s, stl);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find(stl), std::string::npos);
  EXPECT_FALSE(fs::exists(stl));
  // A 2D mesh as a surface: its triangles, per material.
  const std::string tri = tmp_path("tri.obj");
  ASSERT_TRUE(write_mesh(m, tri).ok());
  EXPECT_NE(slurp(tri).find("\ng material_3\n"), std::string::npos);
  const std::string tstl = tmp_path("tri.stl");
  ASSERT_TRUE(write_mesh(m, tstl).ok());
  EXPECT_EQ(fs::file_size(tstl), 84 + 50 * m.cells.size());
}

// ---- writers: validation and atomicity ---------------------------------------

TEST(MeshIo, WriterRejectsInvalidMeshes) {
  const std::string dir = fs::path(tmp_path("x")).parent_path().string();
  Mesh<3> bad = mesh3(3);
  bad.labels.pop_back();
  Mesh<3> bad_index = mesh3(3);
  bad_index.cells[5][2] = static_cast<std::int32_t>(bad_index.points.size());
  Mesh<3> negative = mesh3(3);
  negative.cells[0][0] = -1;
  Mesh<3> nan = mesh3(3);
  nan.points[3][1] = std::nan("");
  for (const Mesh<3>* m : {&bad, &bad_index, &negative, &nan})
    for (const char* ext : {".vtu", ".msh", ".mesh", ".inp", ".stl", ".obj", ".ply"}) {
      const std::string path = dir + "/invalid" + ext;
      const auto r = write_mesh(*m, path);
      ASSERT_FALSE(r.ok()) << ext;
      EXPECT_NE(r.error().find(path), std::string::npos) << r.error();
      EXPECT_EQ(r.error().find('\n'), std::string::npos) << r.error();
      EXPECT_FALSE(fs::exists(path)) << path;
    }
  MeshWriteOptions o;
  o.msh_version = 30;
  EXPECT_FALSE(write_mesh(mesh3(3), dir + "/v30.msh", o).ok());
  EXPECT_FALSE(write_mesh(mesh3(3), dir + "/x.unknown").ok());
  EXPECT_FALSE(write_interfaces(extract_interfaces(mesh3(3), 0), dir + "/i.msh").ok());
  for (const auto& e : dir_entries(dir)) EXPECT_EQ(e.find(".tmp-"), std::string::npos) << e;
}

TEST(MeshIo, WriteIntoMissingDirectoryFailsCleanly) {
  const std::string dir = fs::path(tmp_path("x")).parent_path().string() + "/does/not/exist";
  for (const char* ext : {".vtu", ".msh", ".mesh", ".inp", ".stl", ".obj", ".ply"}) {
    const std::string path = dir + "/m" + ext;
    const auto r = write_mesh(mesh3(3), path);
    ASSERT_FALSE(r.ok()) << ext;
    EXPECT_NE(r.error().find(path), std::string::npos) << r.error();
    EXPECT_EQ(r.error().find('\n'), std::string::npos) << r.error();
  }
  EXPECT_FALSE(fs::exists(fs::path(dir).parent_path()));
}

// A write that fails halfway (file size limit) leaves neither the file nor its
// temporary, and an existing file is left untouched.
TEST(MeshIo, FailedWriteLeavesNoTemporary) {
  const std::string path = tmp_path("limited.vtu");
  const std::string dir = fs::path(path).parent_path().string();
  spit(path, "old contents");
  const Mesh<3> m = mesh3(8);
  rlimit old{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  auto* prev = signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::vector<Result<void>> results;
  for (const auto& v : readable_variants()) results.push_back(write_mesh(m, dir + "/limited" + v.ext, v.options));
  results.push_back(write_mesh(m, dir + "/limited.inp"));
  results.push_back(write_mesh(m, dir + "/limited.ply"));
  setrlimit(RLIMIT_FSIZE, &old);
  signal(SIGXFSZ, prev);
  for (const auto& r : results) {
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find(dir + "/limited."), std::string::npos) << r.error();
    EXPECT_EQ(r.error().find('\n'), std::string::npos) << r.error();
  }
  EXPECT_EQ(slurp(path), "old contents");
  for (const auto& e : dir_entries(dir)) EXPECT_TRUE(e == "limited.vtu") << "left behind: " << e;
}

TEST(MeshIo, RenameOntoADirectoryFails) {
  const std::string path = tmp_path("adir.vtu");
  fs::create_directories(path);
  const auto r = write_mesh(mesh3(3), path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find(path), std::string::npos);
  for (const auto& e : dir_entries(fs::path(path).parent_path().string())) EXPECT_EQ(e, "adir.vtu");
}

// ---- readers: broken input ---------------------------------------------------

TEST(MeshIo, ReaderErrors) {
  const std::string dir = fs::path(tmp_path("x")).parent_path().string();
  const Mesh<3> m = mesh3();
  // Truncated binary VTU (inside the appended data).
  const std::string vtu = dir + "/ok.vtu";
  ASSERT_TRUE(write_mesh(m, vtu).ok());
  const std::string vbytes = slurp(vtu);
  spit(dir + "/trunc.vtu", vbytes.substr(0, vbytes.size() / 2));
  expect_read_error(dir + "/trunc.vtu", "truncated");
  spit(dir + "/trunc_xml.vtu", vbytes.substr(0, 200));
  expect_read_error(dir + "/trunc_xml.vtu");
  // Bad base64.
  spit(dir + "/b64.vtu", vtu_doc("", "AAAA!!!!%%%%", b64(std::string(44, '\0')), "4 8 10", b64(std::string(7, '\0')),
                                 b64(std::string(16, '\0'))));
  expect_read_error(dir + "/b64.vtu", "base64");
  // Corrupt zlib data and an absurd compression header.
  std::string z = zlib_array(raw_bytes(kPts), 32);
  z[z.size() - 8] = z[z.size() - 8] == 'A' ? 'B' : 'A';
  spit(dir + "/zlib.vtu", vtu_doc(" compressor=\"vtkZLibDataCompressor\"", z, zlib_array(raw_bytes(kConn), 16),
                                  "4 8 10", zlib_array(raw_bytes(kTypes), 2), zlib_array(raw_bytes(kLabels), 8)));
  expect_read_error(dir + "/zlib.vtu");
  const std::vector<std::uint32_t> absurd = {1, 0xffffffffu, 0, 10};
  spit(dir + "/zhead.vtu", vtu_doc(" compressor=\"vtkZLibDataCompressor\"", b64(raw_bytes(absurd)) + b64("xxxxxxxxxx"),
                                   zlib_array(raw_bytes(kConn), 16), "4 8 10", zlib_array(raw_bytes(kTypes), 2),
                                   zlib_array(raw_bytes(kLabels), 8)));
  expect_read_error(dir + "/zhead.vtu");
  // Huge counts, offsets going backwards, wrong type.
  spit(dir + "/huge.vtu", vtu_doc("", "0 0 0", b64(std::string(44, '\0')), "4 8 10", b64(std::string(7, '\0')),
                                  b64(std::string(16, '\0')), "ascii", 1000000000000ull, 3));
  expect_read_error(dir + "/huge.vtu", "NumberOfPoints");
  spit(dir + "/offs.vtu", vtu_doc("", plain_array(raw_bytes(kPts)), plain_array(raw_bytes(kConn)), "4 3 10",
                                  plain_array(raw_bytes(kTypes)), plain_array(raw_bytes(kLabels))));
  expect_read_error(dir + "/offs.vtu", "offsets");
  spit(dir + "/poly.vtu", "<?xml version=\"1.0\"?><VTKFile type=\"PolyData\"></VTKFile>");
  expect_read_error(dir + "/poly.vtu", "UnstructuredGrid");

  // MSH: absurd node count, truncation mid-elements, garbage tokens, bad refs.
  spit(dir + "/huge.msh", "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1000000000000 1 1000000000000\n"
                          "3 1 0 1000000000000\n1\n2\n3\n$EndNodes\n");
  expect_read_error(dir + "/huge.msh", "1000000000000");
  spit(dir + "/huge22.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1000000000000\n1 0 0 0\n$EndNodes\n");
  expect_read_error(dir + "/huge22.msh", "1000000000000");
  for (const auto& v : readable_variants()) {
    if (v.ext != ".msh") continue;
    const std::string ok = dir + "/ok_" + v.name + ".msh";
    ASSERT_TRUE(write_mesh(m, ok, v.options).ok());
    const std::string bytes = slurp(ok);
    const std::size_t el = bytes.find("$Elements");
    ASSERT_NE(el, std::string::npos);
    const std::string cut = dir + "/cut_" + v.name + ".msh";
    spit(cut, bytes.substr(0, el + (bytes.size() - el) / 2));
    expect_read_error(cut, "$Elements");
  }
  spit(dir + "/word.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n2\n1 0 0 zero\n2 1 1 1\n$EndNodes\n");
  expect_read_error(dir + "/word.msh", "line 6");
  spit(dir + "/ref.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n"
                         "$EndNodes\n$Elements\n1\n1 4 2 1 1 1 2 3 99\n$EndElements\n");
  expect_read_error(dir + "/ref.msh", "node 99");
  spit(dir + "/v40.msh", "$MeshFormat\n4 0 8\n$EndMeshFormat\n");
  expect_read_error(dir + "/v40.msh", "not supported");

  // Medit: index out of range, non-numeric, missing sections.
  spit(dir + "/range.mesh", "MeshVersionFormatted 2\nDimension 3\nVertices\n4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n"
                            "Tetrahedra\n1\n1 2 3 5 1\nEnd\n");
  expect_read_error(dir + "/range.mesh", "line 11");
  spit(dir + "/nan.mesh", "MeshVersionFormatted 2\nDimension 3\nVertices\n1\n0 x 0 0\nEnd\n");
  expect_read_error(dir + "/nan.mesh", "line 5");
  spit(dir + "/count.mesh", "MeshVersionFormatted 2\nDimension 3\nVertices\n99999999999\n0 0 0 0\nEnd\n");
  expect_read_error(dir + "/count.mesh");

  // Empty files, random bytes, missing files, directories, unreadable formats.
  std::mt19937 rng(7);
  for (const char* ext : {".vtu", ".msh", ".mesh"}) {
    spit(dir + "/empty" + ext, "");
    expect_read_error(dir + "/empty" + ext, "empty");
    std::string noise(3000, '\0');
    for (auto& c : noise) c = static_cast<char>(rng());
    spit(dir + "/noise" + ext, noise);
    expect_read_error(dir + "/noise" + ext);
    expect_read_error(dir + "/missing" + ext, "cannot open");
  }
  fs::create_directories(dir + "/folder.msh");
  expect_read_error(dir + "/folder.msh", "directory");
  spit(dir + "/x.inp", "*NODE\n");
  expect_read_error(dir + "/x.inp", "not supported");
}

// Every prefix and many corrupted copies of valid files: the reader must
// return a mesh or a one-line error, never crash (run under ASan too).
TEST(MeshIo, ReaderSurvivesTruncationAndCorruption) {
  const std::string dir = fs::path(tmp_path("x")).parent_path().string();
  const Mesh<3> m = mesh3(3);
  std::mt19937 rng(12345);
  for (const auto& v : readable_variants()) {
    const std::string ok = dir + "/src_" + v.name + v.ext;
    ASSERT_TRUE(write_mesh(m, ok, v.options).ok());
    const std::string bytes = slurp(ok);
    const std::string bad = dir + "/bad_" + v.name + v.ext;
    const std::size_t step = std::max<std::size_t>(1, bytes.size() / 80);
    for (std::size_t n = 0; n < bytes.size(); n += step) {
      spit(bad, bytes.substr(0, n));
      const auto r = read_mesh(bad);
      if (!r.ok()) {
        ASSERT_NE(r.error().find(bad), std::string::npos) << r.error();
        ASSERT_EQ(r.error().find('\n'), std::string::npos) << r.error();
      }
    }
    for (int trial = 0; trial < 80; ++trial) {
      std::string c = bytes;
      for (int k = 0; k < 1 + trial % 4; ++k) c[rng() % c.size()] = static_cast<char>(rng());
      spit(bad, c);
      const auto r = read_mesh(bad);
      if (!r.ok()) {
        ASSERT_NE(r.error().find(bad), std::string::npos) << r.error();
        ASSERT_EQ(r.error().find('\n'), std::string::npos) << r.error();
      }
    }
  }
}
