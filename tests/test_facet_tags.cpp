// Facet tags (mesh_io.hpp): on phantoms and random images, meshed by hord and
// by the reference voxel mesher, the facets tagged (A, B) are exactly the
// faces shared by an A cell and a B cell, and boundary_A exactly A's faces with
// nothing on the other side; each facet is oriented from sides[0] into
// sides[1]; the tag numbering is the sorted pairs. Then the writers: the
// facets appear in .msh (4.1/2.2, ASCII/binary), .mesh, .vtu and .xdmf, hord's
// readers still read the volume unchanged, and multi-file formats are created
// atomically. Real readers (meshio, gmsh, VTK, dolfinx) are in
// tests/python/test_facet_tags.py.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "hord/mesh_io.hpp"
#include "hord/mesher.hpp"
#include "hord/phantom.hpp"
#include "support/random_images.hpp"
#include "support/paths.hpp"
#include "support/voxel_mesher.hpp"

namespace hord {
namespace {

template <int D>
using Key = std::array<std::int32_t, D>;

template <int D>
Key<D> sorted(Key<D> k) {
  std::sort(k.begin(), k.end());
  return k;
}

// Brute force from the cells alone: every face of every cell, by its sorted
// vertices; a face of one cell is against the outside (= background).
template <int D>
std::map<Key<D>, std::array<std::int32_t, 2>> expected_facets(const Mesh<D>& mesh, std::int32_t background) {
  std::map<Key<D>, std::vector<std::int32_t>> faces;
  for (std::size_t c = 0; c < mesh.cells.size(); ++c)
    for (int skip = 0; skip <= D; ++skip) {
      Key<D> k{};
      std::size_t n = 0;
      for (int v = 0; v <= D; ++v)
        if (v != skip) k[n++] = mesh.cells[c][static_cast<std::size_t>(v)];
      faces[sorted<D>(k)].push_back(mesh.labels[c]);
    }
  std::map<Key<D>, std::array<std::int32_t, 2>> out;
  for (const auto& [k, labels] : faces) {
    EXPECT_LE(labels.size(), 2u) << "non-manifold face in the test mesh";
    std::array<std::int32_t, 2> pair{labels[0], labels.size() == 1 ? background : labels[1]};
    if (labels.size() == 2 && pair[0] == pair[1]) continue;  // inside one material
    if (pair[0] > pair[1]) std::swap(pair[0], pair[1]);
    out[k] = pair;
  }
  return out;
}

// Signed volume (3D) / area (2D) of the facet with point p: negative when p is
// on the side the facet's normal points away from.
double side_of(const Mesh<3>& m, const Key<3>& f, std::int32_t p) {
  const auto& a = m.points[static_cast<std::size_t>(f[0])];
  const auto& b = m.points[static_cast<std::size_t>(f[1])];
  const auto& c = m.points[static_cast<std::size_t>(f[2])];
  const auto& d = m.points[static_cast<std::size_t>(p)];
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]},
               w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}
double side_of(const Mesh<2>& m, const Key<2>& f, std::int32_t p) {
  // Segment a->b has its normal (dy, -dx) to the right: p left of it is behind.
  const auto& a = m.points[static_cast<std::size_t>(f[0])];
  const auto& b = m.points[static_cast<std::size_t>(f[1])];
  const auto& c = m.points[static_cast<std::size_t>(p)];
  return -((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

template <int D>
void expect_exact_tags(const Mesh<D>& mesh, std::int32_t background, const std::string& what) {
  const FacetTags<D> ft = facet_tags(mesh, background);
  const auto want = expected_facets(mesh, background);
  ASSERT_EQ(ft.facets.size(), want.size()) << what;
  ASSERT_EQ(ft.tags.size(), ft.facets.size()) << what;
  ASSERT_EQ(ft.begin.size(), ft.pairs.size() + 1) << what;
  EXPECT_TRUE(std::is_sorted(ft.pairs.begin(), ft.pairs.end())) << what;
  EXPECT_TRUE(std::adjacent_find(ft.pairs.begin(), ft.pairs.end()) == ft.pairs.end()) << what;
  // Cells by sorted face, for the orientation check.
  std::map<Key<D>, std::vector<std::size_t>> cells_of;
  for (std::size_t c = 0; c < mesh.cells.size(); ++c)
    for (int skip = 0; skip <= D; ++skip) {
      Key<D> k{};
      std::size_t n = 0;
      for (int v = 0; v <= D; ++v)
        if (v != skip) k[n++] = mesh.cells[c][static_cast<std::size_t>(v)];
      cells_of[sorted<D>(k)].push_back(c);
    }
  std::map<std::array<std::int32_t, 2>, std::size_t> per_pair, want_per_pair;
  for (const auto& [k, p] : want) ++want_per_pair[p];
  std::size_t bad_pair = 0, bad_orientation = 0, duplicates = 0;
  std::map<Key<D>, int> seen;
  for (std::size_t i = 0; i < ft.facets.size(); ++i) {
    const std::int32_t t = ft.tags[i];
    ASSERT_TRUE(t >= 1 && static_cast<std::size_t>(t) <= ft.pairs.size()) << what;
    ASSERT_TRUE(i >= ft.begin[static_cast<std::size_t>(t) - 1] && i < ft.begin[static_cast<std::size_t>(t)]) << what;
    const auto pair = ft.pairs[static_cast<std::size_t>(t) - 1];
    ++per_pair[pair];
    const Key<D> k = sorted<D>(ft.facets[i]);
    if (seen[k]++) ++duplicates;
    const auto it = want.find(k);
    if (it == want.end() || it->second != pair) {
      ++bad_pair;
      continue;
    }
    const auto s = ft.sides[i];
    EXPECT_EQ((std::array<std::int32_t, 2>{std::min(s[0], s[1]), std::max(s[0], s[1])}), pair) << what;
    // Orientation: the cell behind the normal has label sides[0], the one in
    // front (if any) sides[1]; a boundary facet points into the background.
    if (pair[0] != pair[1]) {
      if (pair[0] == background || pair[1] == background) EXPECT_EQ(s[1], background) << what;
      else EXPECT_LT(s[0], s[1]) << what;
    }
    for (const std::size_t c : cells_of[k]) {
      std::int32_t opposite = -1;
      for (const std::int32_t v : mesh.cells[c])
        if (std::find(k.begin(), k.end(), v) == k.end()) opposite = v;
      const double side = side_of(mesh, ft.facets[i], opposite);
      const bool behind = side < 0;
      const bool as_expected = cells_of[k].size() == 1 ? behind && mesh.labels[c] == s[0]
                                                       : (behind ? mesh.labels[c] == s[0] : mesh.labels[c] == s[1]);
      if (!as_expected) ++bad_orientation;
    }
  }
  EXPECT_EQ(bad_pair, 0u) << what;
  EXPECT_EQ(bad_orientation, 0u) << what;
  EXPECT_EQ(duplicates, 0u) << what;
  EXPECT_EQ(per_pair, want_per_pair) << what;
  for (std::size_t t = 0; t < ft.pairs.size(); ++t)
    EXPECT_EQ(ft.begin[t + 1] - ft.begin[t], want_per_pair[ft.pairs[t]]) << what << " tag " << t + 1;
}

template <int D>
Mesh<D> hord_mesh(const LabelImage<D>& im, double h, bool decimate, bool keep_background = false) {
  MeshOptions o;
  o.angle = 15;
  o.h_im = o.h_mi = h;
  o.decimate = decimate;
  o.verify = false;
  o.keep_background = keep_background;
  auto r = make_mesh(im, o);
  EXPECT_TRUE(r.ok()) << r.error();
  return r.ok() ? r->mesh : Mesh<D>{};
}

Image3 random_image3(unsigned seed, int n, int labels) {
  std::mt19937 rng(seed);
  return test::random_balls(rng, n, labels);
}

Image2 random_image2(unsigned seed, int n, int labels) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pos(0, n - 1), lab(0, labels);
  Image2 im;
  im.dims = {n, n};
  im.labels.resize(static_cast<std::size_t>(n * n));
  std::vector<std::array<int, 3>> sites;
  for (int k = 0; k < 6; ++k) sites.push_back({pos(rng), pos(rng), lab(rng)});
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      std::size_t best = 0;
      long bd = 1L << 40;
      for (std::size_t k = 0; k < sites.size(); ++k) {
        const long d = long(x - sites[k][0]) * (x - sites[k][0]) + long(y - sites[k][1]) * (y - sites[k][1]);
        if (d < bd) bd = d, best = k;
      }
      im.labels[static_cast<std::size_t>(y * n + x)] = static_cast<Label>(sites[best][2]);
    }
  return im;
}

TEST(FacetTags, Phantoms) {
  for (const auto& p : phantom_catalogue()) {
    auto im = make_phantom(p.name, 20);
    ASSERT_TRUE(im.ok()) << im.error();
    if (p.dim == 3) {
      const Image3& i3 = std::get<Image3>(im.value());
      expect_exact_tags(hord_mesh(i3, 1.0, true), 0, p.name + " (hord)");
      expect_exact_tags(test::voxel_mesh(i3), 0, p.name + " (voxels)");
    } else {
      const Image2& i2 = std::get<Image2>(im.value());
      expect_exact_tags(hord_mesh(i2, 1.0, true), 0, p.name + " (hord 2D)");
      expect_exact_tags(test::voxel_mesh(i2), 0, p.name + " (voxels 2D)");
    }
  }
}

TEST(FacetTags, RandomImages3D) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const Image3 im = random_image3(seed, 12, 2 + static_cast<int>(seed % 3));
    const std::string what = "random 3D seed " + std::to_string(seed);
    expect_exact_tags(hord_mesh(im, static_cast<double>(seed % 3), seed % 2 == 0), 0, what);
    expect_exact_tags(test::voxel_mesh(im), 0, what + " (voxels)");
    // Another background: label 1 is then the outside, and 0 a material.
    expect_exact_tags(test::voxel_mesh(im, 1), 1, what + " (voxels, background 1)");
  }
}

TEST(FacetTags, RandomImages2D) {
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const Image2 im = random_image2(seed, 24, 2 + static_cast<int>(seed % 3));
    const std::string what = "random 2D seed " + std::to_string(seed);
    expect_exact_tags(hord_mesh(im, static_cast<double>(seed % 3), true), 0, what);
    expect_exact_tags(test::voxel_mesh(im), 0, what + " (voxels)");
  }
}

// With --keep-background the background cells are a material: hull facets of
// background cells are tagged (bg, bg) = boundary_0, and facets between A and
// background cells (A, bg) like A's hull facets.
TEST(FacetTags, KeptBackground) {
  const Image3 im = random_image3(3, 10, 2);
  const Mesh<3> m = hord_mesh(im, 1.0, false, true);
  ASSERT_FALSE(m.cells.empty());
  expect_exact_tags(m, 0, "keep background");
  const FacetTags<3> ft = facet_tags(m, 0);
  ASSERT_FALSE(ft.pairs.empty());
  EXPECT_EQ(ft.pairs[0], (std::array<std::int32_t, 2>{0, 0}));
  EXPECT_EQ(facet_tag_name(ft.pairs[0], 0), "boundary_0");
}

TEST(FacetTags, NamesAndPaths) {
  EXPECT_EQ(facet_tag_name({0, 5}, 0), "boundary_5");
  EXPECT_EQ(facet_tag_name({-3, 7}, 7), "boundary_-3");
  EXPECT_EQ(facet_tag_name({2, 9}, 0), "interface_2_9");
  EXPECT_EQ(facet_tag_name({-2, 9}, 0), "interface_-2_9");
  EXPECT_EQ(facets_vtu_path("dir.v/out.vtu"), "dir.v/out_facets.vtu");
  EXPECT_EQ(facets_vtu_path("out"), "out_facets.vtu");
  EXPECT_EQ(xdmf_h5_path("a/b.c/aal.xdmf"), "a/b.c/aal.h5");
}

TEST(FacetTags, NonManifoldMeshIsAnError) {
  Mesh<2> m;
  m.points = {{0, 0}, {1, 0}, {0, 1}, {0, -1}, {1, 1}};
  m.cells = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  m.labels = {1, 2, 3};
  EXPECT_THROW(facet_tags(m, 0), Failure);
  const std::string out = test::tmp_path("nm.msh");
  MeshWriteOptions o;
  o.write_facets = true;
  auto r = write_mesh(m, out, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("nm.msh: "), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("three or more"), std::string::npos) << r.error();
  EXPECT_FALSE(std::filesystem::exists(out));
}

// ---- writers ----------------------------------------------------------------

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

Mesh<3> small_mesh3() { return test::voxel_mesh(random_image3(5, 6, 3)); }

// The volume read back is the mesh written (facets do not disturb the readers).
template <int D>
void expect_reads_back(const Mesh<D>& m, const std::string& path) {
  auto r = read_mesh(path);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_TRUE(std::holds_alternative<Mesh<D>>(r.value())) << path;
  const auto& got = std::get<Mesh<D>>(r.value());
  EXPECT_EQ(got.cells, m.cells) << path;
  EXPECT_EQ(got.labels, m.labels) << path;
  EXPECT_EQ(got.points.size(), m.points.size()) << path;
}

TEST(FacetTagsWrite, MshAsciiLayout41) {
  const Mesh<3> m = small_mesh3();
  const FacetTags<3> ft = facet_tags(m, 0);
  const std::string path = test::tmp_path("m.msh");
  MeshWriteOptions o;
  o.write_facets = true;
  ASSERT_TRUE(write_mesh(m, path, o).ok());
  expect_reads_back(m, path);
  const std::string text = slurp(path);
  // Names of dimension 2 for every tag.
  for (std::size_t t = 0; t < ft.pairs.size(); ++t)
    EXPECT_NE(text.find(fmt::format("\n2 {} \"{}\"\n", t + 1, facet_tag_name(ft.pairs[t], 0))), std::string::npos)
        << t + 1;
  // $Entities: counts, and each volume bounded by the tags of its pairs.
  std::istringstream in(text.substr(text.find("$Entities\n") + 10));
  std::size_t n0, n1, n2, n3;
  in >> n0 >> n1 >> n2 >> n3;
  EXPECT_EQ(n0, 0u);
  EXPECT_EQ(n1, 0u);
  EXPECT_EQ(n2, ft.pairs.size());
  EXPECT_EQ(n3, 3u);
  for (std::size_t i = 0; i < n2; ++i) {
    int tag, nphys, ptag, nb;
    double box[6];
    in >> tag;
    for (double& x : box) in >> x;
    in >> nphys >> ptag >> nb;
    EXPECT_EQ(tag, static_cast<int>(i + 1));
    EXPECT_EQ(nphys, 1);
    EXPECT_EQ(ptag, tag);
    EXPECT_EQ(nb, 0);
  }
  for (std::size_t i = 0; i < n3; ++i) {
    int tag, nphys, ptag;
    std::size_t nb;
    double box[6];
    in >> tag;
    for (double& x : box) in >> x;
    in >> nphys >> ptag >> nb;
    std::vector<int> want;
    for (std::size_t t = 0; t < ft.pairs.size(); ++t) {
      const auto& s = ft.sides[ft.begin[t]];
      if (s[0] == tag) want.push_back(static_cast<int>(t + 1));
      else if (s[1] == tag) want.push_back(-static_cast<int>(t + 1));
    }
    std::vector<int> got(nb);
    for (int& x : got) in >> x;
    EXPECT_EQ(got, want) << "volume " << tag;
    EXPECT_FALSE(got.empty());
  }
  // $Elements: cells + facets, the facet blocks of dimension 2 and type 2.
  const std::size_t e = text.find("$Elements\n");
  std::istringstream el(text.substr(e + 10));
  std::size_t nblocks, total, lo, hi;
  el >> nblocks >> total >> lo >> hi;
  EXPECT_EQ(nblocks, 3 + ft.pairs.size());
  EXPECT_EQ(total, m.cells.size() + ft.facets.size());
  EXPECT_EQ(hi, total);
  EXPECT_NE(text.find(fmt::format("\n2 1 2 {}\n", ft.begin[1] - ft.begin[0])), std::string::npos);
}

TEST(FacetTagsWrite, EveryVariantReadsBackAndCarriesTheFacets) {
  const Mesh<3> m3 = small_mesh3();
  const Mesh<2> m2 = test::voxel_mesh(random_image2(4, 8, 3));
  const FacetTags<3> f3 = facet_tags(m3, 0);
  const FacetTags<2> f2 = facet_tags(m2, 0);
  for (const int version : {41, 22})
    for (const bool binary : {false, true}) {
      MeshWriteOptions o;
      o.write_facets = true;
      o.msh_version = version;
      o.msh_binary = binary;
      const std::string p3 = test::tmp_path(fmt::format("v{}{}_3.msh", version, binary ? "b" : "a"));
      const std::string p2 = test::tmp_path(fmt::format("v{}{}_2.msh", version, binary ? "b" : "a"));
      ASSERT_TRUE(write_mesh(m3, p3, o).ok());
      ASSERT_TRUE(write_mesh(m2, p2, o).ok());
      expect_reads_back(m3, p3);
      expect_reads_back(m2, p2);
      MeshReadInfo info;
      ASSERT_TRUE(read_mesh(p3, {}, &info).ok());
      EXPECT_EQ(info.ignored_cells, f3.facets.size()) << p3 << ": the facet triangles are there (and skipped)";
      ASSERT_TRUE(read_mesh(p2, {}, &info).ok());
      EXPECT_EQ(info.ignored_cells, f2.facets.size()) << p2 << ": the facet lines are there (and skipped)";
      // Without facets: no extra elements.
      o.write_facets = false;
      ASSERT_TRUE(write_mesh(m3, p3, o).ok());
      ASSERT_TRUE(read_mesh(p3, {}, &info).ok());
      EXPECT_EQ(info.ignored_cells, 0u);
    }
  MeshWriteOptions o;
  o.write_facets = true;
  const std::string medit = test::tmp_path("m.mesh");
  ASSERT_TRUE(write_mesh(m3, medit, o).ok());
  expect_reads_back(m3, medit);
  const std::string text = slurp(medit);
  EXPECT_NE(text.find(fmt::format("\nTriangles\n{}\n", f3.facets.size())), std::string::npos);
  const std::string medit2 = test::tmp_path("m2.mesh");
  ASSERT_TRUE(write_mesh(m2, medit2, o).ok());
  expect_reads_back(m2, medit2);
  EXPECT_NE(slurp(medit2).find(fmt::format("\nEdges\n{}\n", f2.facets.size())), std::string::npos);

  const std::string vtu = test::tmp_path("m.vtu");
  ASSERT_TRUE(write_mesh(m3, vtu, o).ok());
  expect_reads_back(m3, vtu);
  const std::string fv = test::tmp_path("m_facets.vtu");
  ASSERT_TRUE(std::filesystem::exists(fv));
  // The facet file is a VTU of triangles; hord reads it as a 3D surface (error)
  // or, with its z = 0 test, not at all, so check its header instead.
  EXPECT_NE(slurp(fv).find(fmt::format("NumberOfCells=\"{}\"", f3.facets.size())), std::string::npos);
  EXPECT_NE(slurp(fv).find("Name=\"material_a\""), std::string::npos);
}

// Reads an int64/int32 dataset of the HDF5 file as int64 values.
std::vector<std::int64_t> read_h5(const std::string& path, const char* name, std::vector<hsize_t>* dims) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << path;
  const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  EXPECT_GE(d, 0) << name;
  const hid_t s = H5Dget_space(d);
  dims->assign(2, 0);
  H5Sget_simple_extent_dims(s, dims->data(), nullptr);
  std::vector<std::int64_t> v((*dims)[0] * (*dims)[1]);
  if (!v.empty()) {
    EXPECT_GE(H5Dread(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  }
  H5Sclose(s);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

TEST(FacetTagsWrite, XdmfDatasetsHoldTheMeshAndTags) {
  const Mesh<3> m = small_mesh3();
  const FacetTags<3> ft = facet_tags(m, 0);
  const std::string path = test::tmp_path("m.xdmf");
  MeshWriteOptions o;
  o.write_facets = true;
  ASSERT_TRUE(write_mesh(m, path, o).ok());
  const std::string h5 = test::tmp_path("m.h5");
  ASSERT_TRUE(std::filesystem::exists(h5));
  std::vector<hsize_t> dims;
  const auto topo = read_h5(h5, "/Mesh/mesh/topology", &dims);
  EXPECT_EQ(dims, (std::vector<hsize_t>{m.cells.size(), 4}));
  for (std::size_t c = 0; c < m.cells.size(); ++c)
    for (std::size_t k = 0; k < 4; ++k) ASSERT_EQ(topo[c * 4 + k], m.cells[c][k]);
  const auto labels = read_h5(h5, "/MeshTags/cell_tags/Values", &dims);
  EXPECT_EQ(dims, (std::vector<hsize_t>{m.cells.size(), 1}));
  EXPECT_TRUE(std::equal(labels.begin(), labels.end(), m.labels.begin(), m.labels.end()));
  const auto ftopo = read_h5(h5, "/MeshTags/facet_tags/topology", &dims);
  EXPECT_EQ(dims, (std::vector<hsize_t>{ft.facets.size(), 3}));
  for (std::size_t i = 0; i < ft.facets.size(); ++i)
    for (std::size_t k = 0; k < 3; ++k) ASSERT_EQ(ftopo[i * 3 + k], ft.facets[i][k]);
  const auto values = read_h5(h5, "/MeshTags/facet_tags/Values", &dims);
  EXPECT_TRUE(std::equal(values.begin(), values.end(), ft.tags.begin(), ft.tags.end()));
  const std::string xml = slurp(path);
  for (const char* grid : {"Name=\"mesh\"", "Name=\"cell_tags\"", "Name=\"facet_tags\""})
    EXPECT_NE(xml.find(grid), std::string::npos) << grid;
  EXPECT_NE(xml.find("m.h5:/Mesh/mesh/geometry"), std::string::npos);
  // No facets: no facet grid.
  o.write_facets = false;
  ASSERT_TRUE(write_mesh(m, path, o).ok());
  EXPECT_EQ(slurp(path).find("facet_tags"), std::string::npos);
}

TEST(FacetTagsWrite, TwoFileFormatsLeaveNothingOnFailure) {
  const Mesh<3> m = small_mesh3();
  MeshWriteOptions o;
  o.write_facets = true;
  const std::string dir = test::tmp_path("d");
  std::filesystem::create_directories(dir);
  // The second file's name is taken by a directory: the write fails, and
  // neither file nor any temporary is left.
  std::filesystem::create_directories(dir + "/a.h5/x");
  auto r = write_mesh(m, dir + "/a.xdmf", o);
  EXPECT_FALSE(r.ok());
  std::filesystem::create_directories(dir + "/b_facets.vtu/x");
  r = write_mesh(m, dir + "/b.vtu", o);
  EXPECT_FALSE(r.ok());
  std::vector<std::string> left;
  for (const auto& e : std::filesystem::directory_iterator(dir)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"a.h5", "b_facets.vtu"}));
}

}  // namespace
}  // namespace hord

namespace hord {
namespace {

// An empty mesh (and one with points but no cells) still gives valid files
// in every tagged format: zero facets, no facet groups.
TEST(FacetTagsWrite, EmptyMeshes) {
  Mesh<3> empty;
  Mesh<3> points_only;
  points_only.points = {{0, 0, 0}, {1, 0, 0}};
  MeshWriteOptions o;
  o.write_facets = true;
  for (const Mesh<3>* m : {&empty, &points_only})
    for (const char* ext : {".msh", ".mesh", ".vtu", ".xdmf"}) {
      const std::string path = test::tmp_path(std::string(m == &empty ? "empty" : "points") + ext);
      auto r = write_mesh(*m, path, o);
      EXPECT_TRUE(r.ok()) << path << ": " << r.error();
      EXPECT_TRUE(std::filesystem::exists(path)) << path;
      EXPECT_TRUE(facet_tags(*m, 0).facets.empty());
    }
  std::vector<hsize_t> dims;
  const auto v = read_h5(test::tmp_path("empty.h5"), "/MeshTags/facet_tags/Values", &dims);
  EXPECT_TRUE(v.empty());
  EXPECT_EQ(dims, (std::vector<hsize_t>{0, 1}));
}

}  // namespace
}  // namespace hord
