// The command line: exit codes, one-line errors, no partial outputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"
#include "hord/phantom.hpp"
#include "support/paths.hpp"
#include "support/run.hpp"
#include "support/voxel_mesher.hpp"

using namespace hord;
using hord::test::kCli;
using hord::test::run;
using hord::test::tmp_path;

namespace {
bool one_line(const std::string& s) { return std::count(s.begin(), s.end(), '\n') == 1; }
}  // namespace

TEST(Cli, PhantomInfoCheck) {
  const auto img = tmp_path("nested.nii.gz");
  auto r = run(kCli, "phantom nested --size 20 -o " + img);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run(kCli, "info " + img);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("labels: 4"), std::string::npos) << r.out;

  auto im = read_label_image_3d(img);
  ASSERT_TRUE(im.ok()) << im.error();
  auto mesh = test::voxel_mesh(*im);
  const auto good = tmp_path("good.vtu");
  ASSERT_TRUE(write_mesh(mesh, good).ok());
  r = run(kCli, "check " + img + " " + good + " --hausdorff 0 --angle 19.47 -q --json " + tmp_path("r.json"));
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("PASS"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(tmp_path("r.json")));

  for (auto& p : mesh.points) p[2] += 2.0;
  const auto bad = tmp_path("shifted.msh");
  ASSERT_TRUE(write_mesh(mesh, bad).ok());
  r = run(kCli, "check " + img + " " + bad + " --hausdorff 1 -q");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("FAIL"), std::string::npos);
  // Without bounds, check only measures.
  r = run(kCli, "check " + img + " " + bad + " -q");
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(Cli, BadInputIsOneLineExitTwo) {
  const auto missing = tmp_path("nope.nii.gz");
  auto r = run(kCli, "info " + missing);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(one_line(r.err)) << r.err;
  EXPECT_NE(r.err.find(missing), std::string::npos) << r.err;

  const auto img = tmp_path("ball.nii.gz");
  ASSERT_EQ(run(kCli, "phantom ball --size 12 -o " + img).code, 0);
  const auto garbage = tmp_path("garbage.vtu");
  {
    std::ofstream f(garbage);
    f << "<VTKFile type=\"UnstructuredGrid\"> not really";
  }
  r = run(kCli, "check " + img + " " + garbage);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(one_line(r.err)) << r.err;

  // A 2D mesh against a 3D image.
  auto disk = make_phantom("disk_hole", 16);
  const auto mesh2 = test::voxel_mesh(std::get<Image2>(disk.value()));
  const auto m2 = tmp_path("disk.vtu");
  ASSERT_TRUE(write_mesh(mesh2, m2).ok());
  r = run(kCli, "check " + img + " " + m2);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(one_line(r.err)) << r.err;

  r = run(kCli, "phantom no_such_thing -o " + tmp_path("x.nii"));
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(std::filesystem::exists(tmp_path("x.nii")));
}

TEST(Cli, MeshThenCheck) {
  const auto img = tmp_path("ball.nii.gz");
  ASSERT_EQ(run(kCli, "phantom ball --size 16 -o " + img).code, 0);
  const auto out = tmp_path("ball.msh");
  auto r = run(kCli, "mesh " + img + " -o " + out + " --angle 15 --hausdorff 1 -q --report " + tmp_path("rep.json"));
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(std::filesystem::exists(out));
  EXPECT_TRUE(std::filesystem::exists(tmp_path("rep.json")));
  r = run(kCli, "check " + img + " " + out + " --angle 15 --hausdorff 1 -q");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  // Bad input: no output file, exit 2, one line.
  const auto out2 = tmp_path("none.vtu");
  r = run(kCli, "mesh " + tmp_path("missing.nii.gz") + " -o " + out2 + " -q");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(one_line(r.err)) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out2));
  r = run(kCli, "mesh " + img + " -o " + out2 + " --angle 40 -q");
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(std::filesystem::exists(out2));
}

// 2D: a 2D image is meshed with triangles; every output format opens in the
// reader and passes hord check; a slice of a 3D image through --slice.
TEST(Cli, Mesh2DThenCheck) {
  const auto img = tmp_path("brain.nii.gz");
  ASSERT_EQ(run(kCli, "phantom brain -o " + img).code, 0);
  for (const char* ext : {".vtu", ".msh", ".mesh"}) {
    const auto out = tmp_path(std::string("brain") + ext);
    auto r = run(kCli, "mesh " + img + " -o " + out + " --angle 19.47 --hausdorff 2 -q --report " + tmp_path("rep.json"));
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("triangles"), std::string::npos) << r.out;
    r = run(kCli, "check " + img + " " + out + " --angle 19.47 --hausdorff 2 -q");
    EXPECT_EQ(r.code, 0) << ext << "\n" << r.out << r.err;
  }
  for (const char* ext : {".obj", ".ply"}) {
    const auto out = tmp_path(std::string("brain") + ext);
    EXPECT_EQ(run(kCli, "mesh " + img + " -o " + out + " -q").code, 0);
    EXPECT_TRUE(std::filesystem::exists(out));
  }
  // Above the 2D stencil bound: refused, no file.
  const auto none = tmp_path("none.vtu");
  auto r = run(kCli, "mesh " + img + " -o " + none + " --angle 46 -q");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(one_line(r.err)) << r.err;
  EXPECT_FALSE(std::filesystem::exists(none));

  // A slice of a 3D phantom, checked against the same slice.
  const auto vol = tmp_path("nested.nii.gz");
  ASSERT_EQ(run(kCli, "phantom nested --size 24 -o " + vol).code, 0);
  const auto sl = tmp_path("slice.vtu");
  r = run(kCli, "mesh " + vol + " --slice z=12 -o " + sl + " --angle 19.47 --hausdorff 1 -q");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  r = run(kCli, "check " + vol + " " + sl + " --slice z=12 --angle 19.47 --hausdorff 1 -q");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  // The same mesh against another slice fails fidelity or topology.
  r = run(kCli, "check " + vol + " " + sl + " --slice z=3 --hausdorff 1 -q");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  for (const char* bad : {"z=99", "w=3", "z=a", "z="}) {
    r = run(kCli, "mesh " + vol + " --slice " + bad + " -o " + none + " -q");
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_TRUE(one_line(r.err)) << r.err;
    EXPECT_FALSE(std::filesystem::exists(none));
  }
}

TEST(Cli, NativeVoxelsAreTheReference) {
  // A non-integer spacing ratio: hord check measures against the native
  // voxels unless --resampled; H = 0 is refused with the smallest bound.
  auto ph = make_phantom("nested", 14);
  ASSERT_TRUE(ph.ok());
  auto im = std::get<Image3>(ph.value());
  im.frame.spacing = {1.0, 1.0, 2.16};
  const auto img = tmp_path("aniso.nii.gz");
  ASSERT_TRUE(write_label_image(im, img).ok());
  const auto out = tmp_path("aniso0.vtu");
  std::filesystem::remove(out);
  auto r = run(kCli, "mesh " + img + " -o " + out + " --hausdorff 0 -q");
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(one_line(r.err)) << r.err;
  EXPECT_NE(r.err.find(img), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cannot be met against the native voxels"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  const auto mesh = tmp_path("aniso1.vtu");
  r = run(kCli, "mesh " + img + " -o " + mesh + " --hausdorff 1 -q");
  ASSERT_EQ(r.code, 0) << r.err;
  r = run(kCli, "check " + img + " " + mesh + " --hausdorff 1 --angle 15 -q");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("reference: native voxels"), std::string::npos) << r.out;
  r = run(kCli, "check " + img + " " + mesh + " --resampled -q");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("reference: isotropic grid"), std::string::npos) << r.out;
  r = run(kCli, "check " + img + " " + mesh + " --resampled --native -q");
  EXPECT_NE(r.code, 0);
}

// Under --mm an unreachable bound is refused with the smallest bound in world
// units, and that suggestion works as given.
TEST(Cli, UnreachableBoundSuggestionIsInTheUsersUnits) {
  auto ph = make_phantom("nested", 14);
  ASSERT_TRUE(ph.ok());
  auto im = std::get<Image3>(ph.value());
  im.frame.spacing = {0.5, 0.5, 1.08};  // ratio 2.16; iso voxels of 0.5 mm
  const auto img = tmp_path("aniso-mm.nii.gz");
  ASSERT_TRUE(write_label_image(im, img).ok());
  const auto out = tmp_path("aniso-mm.vtu");
  std::filesystem::remove(out);
  auto suggestion = [](const std::string& err) {
    const auto at = err.find("use --hausdorff ");
    return at == std::string::npos ? -1.0 : std::stod(err.substr(at + 16));
  };
  auto r = run(kCli, "mesh " + img + " -o " + out + " --hausdorff 0 -q");
  ASSERT_NE(r.code, 0);
  const double in_voxels = suggestion(r.err);
  r = run(kCli, "mesh " + img + " -o " + out + " --hausdorff 0 --mm -q");
  ASSERT_NE(r.code, 0);
  EXPECT_TRUE(one_line(r.err)) << r.err;
  EXPECT_NE(r.err.find("(world units, with --mm)"), std::string::npos) << r.err;
  const double in_mm = suggestion(r.err);
  ASSERT_GT(in_voxels, 0) << r.err;
  // The same bound in both units (0.5 mm per voxel), rounded up to 0.01 mm.
  EXPECT_NEAR(in_mm, 0.5 * in_voxels, 0.0101) << r.err;
  EXPECT_GE(in_mm, 0.5 * in_voxels - 1e-12) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  r = run(kCli, "mesh " + img + " -o " + out + " --mm --hausdorff " + std::to_string(in_mm) + " -q");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(out));
}

// Facet tags: on by default (report key "facet_tags", extra facet elements in
// the .msh, a _facets.vtu, an .h5 next to the .xdmf), off with --no-facets.
TEST(Cli, FacetTagsAndNoFacets) {
  const auto img = tmp_path("nested.nii.gz");
  ASSERT_EQ(run(kCli, "phantom nested --size 16 -o " + img).code, 0);
  const auto msh = tmp_path("n.msh"), rep = tmp_path("n.json");
  auto r = run(kCli, "mesh " + img + " -o " + msh + " --angle 15 --hausdorff 1 -q --no-verify --report " + rep);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("facet tags: "), std::string::npos) << r.out;
  std::ifstream f(rep);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  // Three nested spheres: boundary_1 (outermost against the background) and the interfaces 1|2, 2|3.
  for (const char* name : {"\"boundary_1\"", "\"interface_1_2\"", "\"interface_2_3\"", "\"written\": true"})
    EXPECT_NE(text.find(name), std::string::npos) << name << "\n" << text.substr(0, 400);
  MeshReadInfo info;
  ASSERT_TRUE(read_mesh(msh, {}, &info).ok());
  EXPECT_GT(info.ignored_cells, 0u);  // the facet triangles

  r = run(kCli, "mesh " + img + " -o " + msh + " --angle 15 --hausdorff 1 -q --no-verify --no-facets --report " + rep);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(r.out.find("facet tags: "), std::string::npos) << r.out;
  ASSERT_TRUE(read_mesh(msh, {}, &info).ok());
  EXPECT_EQ(info.ignored_cells, 0u);
  std::ifstream g(rep);
  const std::string off((std::istreambuf_iterator<char>(g)), std::istreambuf_iterator<char>());
  EXPECT_NE(off.find("\"written\": false"), std::string::npos);

  // Two-file formats.
  const auto vtu = tmp_path("n.vtu"), xdmf = tmp_path("n.xdmf");
  ASSERT_EQ(run(kCli, "mesh " + img + " -o " + vtu + " --angle 15 -q --no-verify").code, 0);
  EXPECT_TRUE(std::filesystem::exists(tmp_path("n_facets.vtu")));
  ASSERT_EQ(run(kCli, "mesh " + img + " -o " + xdmf + " --angle 15 -q --no-verify").code, 0);
  EXPECT_TRUE(std::filesystem::exists(tmp_path("n.h5")));
  std::filesystem::remove(tmp_path("n_facets.vtu"));
  ASSERT_EQ(run(kCli, "mesh " + img + " -o " + vtu + " --angle 15 -q --no-verify --no-facets").code, 0);
  EXPECT_FALSE(std::filesystem::exists(tmp_path("n_facets.vtu")));
}

TEST(Cli, HugePagesChangeNoOutput) {
  // The CLI re-executes itself with glibc's malloc on transparent huge pages
  // (apps/huge_pages.cpp): off (HORD_HUGE_PAGES=0), on, and on after a tunable
  // the user set already, the mesh is the same bytes.
  const std::string img = tmp_path("hp_ball.nii.gz");
  ASSERT_EQ(run(kCli, "phantom ball --size 14 -o " + img).code, 0);
  std::vector<std::string> meshes;
  for (const std::string env : {"HORD_HUGE_PAGES=0", "HORD_HUGE_PAGES=1", "GLIBC_TUNABLES=glibc.malloc.check=0"}) {
    const std::string out = tmp_path("hp_" + std::to_string(meshes.size()) + ".vtu");
    const auto r = run("env " + env + " " + kCli, "mesh " + img + " -o " + out + " --angle 15 --hausdorff 1 -q");
    ASSERT_EQ(r.code, 0) << env << ": " << r.err;
    std::ifstream f(out, std::ios::binary);
    meshes.emplace_back(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  EXPECT_FALSE(meshes[0].empty());
  EXPECT_EQ(meshes[0], meshes[1]);
  EXPECT_EQ(meshes[0], meshes[2]);
}
