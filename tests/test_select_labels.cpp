// Label selection (--labels): the list parser, the image transform, the mesh
// cell filter, and hord mesh / hord check with --labels on a phantom.
#include <gtest/gtest.h>

#include <set>

#include "hord/check.hpp"
#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"
#include "hord/mesher.hpp"
#include "hord/phantom.hpp"
#include "hord/select_labels.hpp"
#include "support/paths.hpp"
#include "support/run.hpp"

using namespace hord;
using hord::test::kCli;
using hord::test::run;
using hord::test::tmp_path;

namespace {
std::vector<LabelSpan> parse(const std::string& s) {
  auto r = parse_label_list(s);
  EXPECT_TRUE(r.ok()) << s << ": " << r.error();
  return r.ok() ? *r : std::vector<LabelSpan>{};
}

Image3 phantom3(const std::string& name, int size) {
  auto p = make_phantom(name, size);
  EXPECT_TRUE(p.ok()) << p.error();
  return std::get<Image3>(p.value());
}

std::set<std::int32_t> labels_of(const std::vector<std::int32_t>& v) { return {v.begin(), v.end()}; }
}  // namespace

TEST(ParseLabelList, SinglesRangesAndMixed) {
  auto k = parse("3,7,12");
  ASSERT_EQ(k.size(), 3u);
  EXPECT_EQ(k[0].first, 3);
  EXPECT_EQ(k[2].last, 12);
  EXPECT_FALSE(k[1].range);
  k = parse("1-40");
  ASSERT_EQ(k.size(), 1u);
  EXPECT_TRUE(k[0].range);
  EXPECT_EQ(k[0].first, 1);
  EXPECT_EQ(k[0].last, 40);
  k = parse(" 1-40 , 45,50 - 52,65535");
  ASSERT_EQ(k.size(), 4u);
  EXPECT_EQ(k[2].first, 50);
  EXPECT_EQ(k[2].last, 52);
  EXPECT_EQ(k[3].first, 65535);
  EXPECT_EQ(label_list_text(k), "1-40,45,50-52,65535");
  EXPECT_EQ(label_list_text(parse(label_list_text(k))), label_list_text(k));
  k = parse("5-5");
  EXPECT_TRUE(k[0].range);
  EXPECT_TRUE(label_selected(parse("3,10-20"), 15));
  EXPECT_TRUE(label_selected(parse("3,10-20"), 3));
  EXPECT_FALSE(label_selected(parse("3,10-20"), 4));
  EXPECT_FALSE(label_selected(parse("3,10-20"), 21));
}

TEST(ParseLabelList, ErrorsNameTheItem) {
  for (const char* bad : {"", " ", "3,", ",3", "3,,4", "x", "3,x", "-5", "5-", "-", "1--5", "70000", "3.5", "5-3", "1-2-3"}) {
    auto r = parse_label_list(bad);
    EXPECT_FALSE(r.ok()) << "'" << bad << "' parsed";
    if (!r.ok()) {
      EXPECT_NE(r.error().find("--labels"), std::string::npos) << r.error();
      EXPECT_EQ(r.error().find('\n'), std::string::npos);
    }
  }
  EXPECT_NE(parse_label_list("3,x").error().find("'x'"), std::string::npos);
  EXPECT_NE(parse_label_list("5-3").error().find("'5-3'"), std::string::npos);
}

TEST(SelectLabels, OthersBecomeBackground) {
  Image3 im;
  im.dims = {4, 3, 2};
  im.labels = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  im.frame.origin = {1, 2, 3};
  auto s = select_labels(im, parse("2,5-7"), 0);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ(s->dims, im.dims);
  EXPECT_EQ(s->frame.origin, im.frame.origin);
  for (std::size_t i = 0; i < im.labels.size(); ++i) {
    const Label l = im.labels[i];
    EXPECT_EQ(s->labels[i], (l == 2 || (l >= 5 && l <= 7)) ? l : 0) << i;
  }
  // Another background label: the others become it.
  s = select_labels(im, parse("3"), 11);
  ASSERT_TRUE(s.ok()) << s.error();
  for (std::size_t i = 0; i < im.labels.size(); ++i) EXPECT_EQ(s->labels[i], im.labels[i] == 3 ? 3 : 11);
  // A range may cover the background and absent labels.
  s = select_labels(im, parse("0-100"), 0);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ(s->labels, im.labels);
}

TEST(SelectLabels, UnknownLabelIsAnErrorNamingIt) {
  Image2 im;
  im.dims = {3, 2};
  im.labels = {0, 1, 1, 4, 4, 0};
  auto s = select_labels(im, parse("1,12"), 0);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("label 12 is not in the image"), std::string::npos) << s.error();
  s = select_labels(im, parse("5-40"), 0);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("5-40"), std::string::npos) << s.error();
  s = select_labels(im, parse("0,1"), 0);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("background"), std::string::npos) << s.error();
  EXPECT_FALSE(select_labels(im, {}, 0).ok());
  EXPECT_TRUE(select_labels(im, parse("2-4"), 0).ok());
}

TEST(SelectLabels, CellsOfOtherLabelsLeaveTheMesh) {
  Mesh<2> m;
  m.points = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  m.cells = {{0, 1, 2}, {1, 3, 2}};
  m.labels = {4, 9};
  const auto s = select_cells(m, parse("9"));
  EXPECT_EQ(s.points.size(), 4u);
  ASSERT_EQ(s.cells.size(), 1u);
  EXPECT_EQ(s.cells[0], (std::array<std::int32_t, 3>{1, 3, 2}));
  EXPECT_EQ(s.labels, std::vector<std::int32_t>{9});
}

// Meshing the selection: only the selected materials, every guarantee for
// them; the mesh of the whole image restricted to the same labels is
// measured the same way by hord check.
TEST(SelectLabels, MeshAndCheckTheSelection) {
  const Image3 im = phantom3("voronoi", 16);
  const auto keep = parse("3,5-6");
  auto sel = select_labels(im, keep, 0);
  ASSERT_TRUE(sel.ok()) << sel.error();
  MeshOptions o;
  o.angle = 15;
  auto r = make_mesh(*sel, o);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(labels_of(r->mesh.labels), (std::set<std::int32_t>{3, 5, 6}));
  ASSERT_TRUE(r->verification);
  EXPECT_TRUE(r->verification->passed());
  // Against the full image the other materials are missing: it fails.
  CheckOptions co;
  co.h_im = co.h_mi = 1.0;
  EXPECT_FALSE(check_mesh(im, r->mesh, co).passed());
}

TEST(SelectLabels, CommandLine) {
  const auto img = tmp_path("voronoi.nii.gz");
  ASSERT_EQ(run(kCli, "phantom voronoi --size 16 -o " + img).code, 0);
  const auto out = tmp_path("sel.vtu");
  const auto rep = tmp_path("sel.json");
  auto r = run(kCli, "mesh " + img + " -o " + out + " --labels 2,4-5 --report " + rep + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  auto m = read_mesh(out);
  ASSERT_TRUE(m.ok()) << m.error();
  EXPECT_EQ(labels_of(std::get<Mesh<3>>(m.value()).labels), (std::set<std::int32_t>{2, 4, 5}));
  r = run(kCli, "check " + img + " " + out + " --labels 2,4-5 --angle 15 --hausdorff 1 -q");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  // The whole image's mesh, checked for the same labels only, passes as well.
  const auto full = tmp_path("full.vtu");
  ASSERT_EQ(run(kCli, "mesh " + img + " -o " + full + " -q").code, 0);
  r = run(kCli, "check " + img + " " + full + " --labels 4 --angle 15 --hausdorff 1 -q");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("material     4"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("material     5"), std::string::npos) << r.out;
  // Without --labels the selection's mesh fails the check (materials missing).
  r = run(kCli, "check " + img + " " + out + " --hausdorff 1 -q");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  // Unknown labels and bad lists: one line, exit 2, nothing written.
  const auto none = tmp_path("none.vtu");
  r = run(kCli, "mesh " + img + " -o " + none + " --labels 2,99 -q");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("label 99 is not in the image"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(img), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(none));
  r = run(kCli, "mesh " + img + " -o " + none + " --labels 2-x -q");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("'2-x'"), std::string::npos) << r.err;
  r = run(kCli, "check " + img + " " + out + " --labels 99 -q");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("label 99 is not in the image"), std::string::npos) << r.err;
}
