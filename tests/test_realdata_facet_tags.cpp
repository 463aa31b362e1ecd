// Facet tags on the full aal atlas (116 labels): the number of tagged facets
// of every material pair equals the count taken from the tetrahedra alone
// (every face by its sorted vertices: a face of one tetrahedron of A is A
// against the background, a face of an A and a B tetrahedron is A|B), and the
// .xdmf written holds exactly these counts per tag in its HDF5 file.
//
// The mesh is hord's decimated mesh of the whole image at H = 2, 15°, which
// this test also holds to every guarantee (it is RealDataMesh.AalFull: full
// aal is meshed once in the suite, for both).
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <map>

#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"
#include "hord/mesher.hpp"
#include "support/mesh_guarantees.hpp"
#include "support/paths.hpp"

using namespace hord;

namespace {

// Pair -> count, from the tetrahedra by sorting all their faces.
std::map<std::array<std::int32_t, 2>, std::size_t> pairs_from_tets(const Mesh<3>& m, std::int32_t background) {
  struct Face {
    std::array<std::int32_t, 3> v;
    std::int32_t label;
  };
  std::vector<Face> faces;
  faces.reserve(m.cells.size() * 4);
  for (std::size_t c = 0; c < m.cells.size(); ++c)
    for (int skip = 0; skip < 4; ++skip) {
      Face f{{}, m.labels[c]};
      std::size_t n = 0;
      for (int k = 0; k < 4; ++k)
        if (k != skip) f.v[n++] = m.cells[c][static_cast<std::size_t>(k)];
      std::sort(f.v.begin(), f.v.end());
      faces.push_back(f);
    }
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) { return a.v < b.v; });
  std::map<std::array<std::int32_t, 2>, std::size_t> count;
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].v == faces[i].v) ++j;
    EXPECT_LE(j - i, 2u) << "a face of three tetrahedra";
    std::array<std::int32_t, 2> p{faces[i].label, j - i == 1 ? background : faces[i + 1].label};
    if (p[0] > p[1]) std::swap(p[0], p[1]);
    if (j - i == 1 || p[0] != p[1]) ++count[p];
    i = j;
  }
  return count;
}

}  // namespace

static void expect_facet_counts(const Mesh<3>& m) {
  const FacetTags<3> ft = facet_tags(m, 0);
  const auto want = pairs_from_tets(m, 0);
  std::map<std::array<std::int32_t, 2>, std::size_t> got;
  for (std::size_t t = 0; t < ft.pairs.size(); ++t) got[ft.pairs[t]] = ft.begin[t + 1] - ft.begin[t];
  EXPECT_EQ(got, want);
  // aal: 116 regions, each with an outer boundary or neighbours, hundreds of interfaces.
  std::size_t boundaries = 0;
  for (const auto& p : ft.pairs) boundaries += p[0] == 0;
  EXPECT_GE(boundaries, 100u);
  EXPECT_GE(ft.pairs.size(), 400u);

  // The .xdmf's HDF5 tag values: the same count per tag.
  const std::string xdmf = test::tmp_path("aal.xdmf");
  MeshWriteOptions wo;
  wo.write_facets = true;
  auto w = write_mesh(m, xdmf, wo);
  ASSERT_TRUE(w.ok()) << w.error();
  const hid_t f = H5Fopen(test::tmp_path("aal.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t d = H5Dopen2(f, "/MeshTags/facet_tags/Values", H5P_DEFAULT);
  ASSERT_GE(d, 0);
  std::vector<std::int32_t> values(ft.tags.size());
  const hid_t s = H5Dget_space(d);
  EXPECT_EQ(H5Sget_simple_extent_npoints(s), static_cast<hssize_t>(values.size()));
  EXPECT_GE(H5Dread(d, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
  H5Sclose(s);
  H5Dclose(d);
  H5Fclose(f);
  std::map<std::array<std::int32_t, 2>, std::size_t> in_file;
  for (const std::int32_t t : values) {
    ASSERT_TRUE(t >= 1 && static_cast<std::size_t>(t) <= ft.pairs.size());
    ++in_file[ft.pairs[static_cast<std::size_t>(t) - 1]];
  }
  EXPECT_EQ(in_file, want);
}

TEST(RealDataMesh, AalFull) {
  HORD_REQUIRE_FILE(test::kAal);
  auto im = read_label_image_3d(test::kAal);
  ASSERT_TRUE(im.ok()) << im.error();
  test::expect_mesh_guarantees<3>(*im, 2.0, 15.0, true, "aal", 0.25, expect_facet_counts);
}
