// `hord_testtool write-sample`: writes a small deterministic labelled mesh in
// one format, plus a JSON file with what a reader must find in it (points,
// cells, labels; for surface formats the facets as coordinates with their
// label pairs, in the order the writer documents). Used by
// tests/python/test_mesh_roundtrip.py to check the files with real readers.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "hord/mesh_io.hpp"
#include "support/voxel_mesher.hpp"
#include "testtool.hpp"

namespace hord::testtool {
namespace {

// A block of 3 materials with a missing corner column (background), in a
// rotated, anisotropic frame so coordinates are not round numbers.
Mesh<3> sample3() {
  Image3 im;
  im.dims = {5, 4, 3};
  im.frame.origin = {1.5, -2.25, 0.125};
  im.frame.spacing = {0.1, 0.2, 0.3};
  const double a = 0.5235987755982988, b = 0.3490658503988659;  // 30 and 20 degrees
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b);
  // Rz(a) * Rx(b), row-major.
  im.frame.direction = {ca, -sa * cb, sa * sb, sa, ca * cb, -ca * sb, 0, sb, cb};
  im.labels.resize(static_cast<std::size_t>(im.size()));
  for (std::int64_t k = 0; k < 3; ++k)
    for (std::int64_t j = 0; j < 4; ++j)
      for (std::int64_t i = 0; i < 5; ++i) {
        Label l = i < 2 ? 1 : (j < 2 ? 2 : 3);
        if (i == 4 && j == 3) l = 0;
        im.labels[static_cast<std::size_t>(im.linear({i, j, k}))] = l;
      }
  return test::voxel_mesh(im);
}

Mesh<2> sample2() {
  Image2 im;
  im.dims = {7, 5};
  im.frame.origin = {-0.7, 3.1};
  im.frame.spacing = {0.1, 0.3};
  const double a = 0.4;
  im.frame.direction = {std::cos(a), -std::sin(a), std::sin(a), std::cos(a)};
  im.labels.resize(static_cast<std::size_t>(im.size()));
  for (std::int64_t j = 0; j < 5; ++j)
    for (std::int64_t i = 0; i < 7; ++i) {
      Label l = i < 3 ? 1 : (j < 2 ? 2 : 4);
      if (i == 6 && j == 4) l = 0;
      im.labels[static_cast<std::size_t>(im.linear({i, j}))] = l;
    }
  return test::voxel_mesh(im);
}

template <int D>
nlohmann::json point3(const Vec<D>& p) {
  nlohmann::json j = nlohmann::json::array();
  for (int a = 0; a < 3; ++a) j.push_back(a < D ? p[a] : 0.0);
  return j;
}

// Facets as coordinates with their group key, grouped by key (stable), as the
// surface writers order them.
template <int D, std::size_t K>
nlohmann::json facets_json(const std::vector<Vec<D>>& points, const std::vector<std::array<std::int32_t, K>>& facets,
                           const std::vector<std::array<std::int32_t, 2>>& keys, bool grouped) {
  std::vector<std::size_t> order(facets.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  if (grouped) std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
  nlohmann::json f = nlohmann::json::array(), k = nlohmann::json::array();
  std::vector<std::array<std::int32_t, 2>> groups(keys);
  std::sort(groups.begin(), groups.end());
  groups.erase(std::unique(groups.begin(), groups.end()), groups.end());
  std::vector<char> used(points.size(), 0);
  for (const std::size_t i : order) {
    nlohmann::json t = nlohmann::json::array();
    for (const std::int32_t v : facets[i]) {
      t.push_back(point3<D>(points[static_cast<std::size_t>(v)]));
      used[static_cast<std::size_t>(v)] = 1;
    }
    f.push_back(t);
    k.push_back({keys[i][0], keys[i][1]});
  }
  nlohmann::json g = nlohmann::json::array();
  for (const auto& x : groups) g.push_back({x[0], x[1]});
  return {{"facets", f},
          {"keys", k},
          {"groups", g},
          {"num_points", std::count(used.begin(), used.end(), 1)},
          {"vertices_per_facet", K}};
}

struct Args {
  int dim = 3;
  std::string format, output, expect;
  int msh_version = 41;
  bool binary = false, interfaces = false, split = false;
  int label_shift = 0;
};

template <int D>
void run(const Args& args, Mesh<D> mesh) {
  for (auto& l : mesh.labels) l += args.label_shift;
  MeshWriteOptions o;
  o.msh_version = args.msh_version;
  o.msh_binary = args.binary;
  o.split_interfaces = args.split;
  nlohmann::json j;
  j["dim"] = D;
  j["format"] = args.format;
  j["msh_version"] = args.msh_version;
  j["binary"] = args.binary;
  j["points"] = nlohmann::json::array();
  for (const auto& p : mesh.points) j["points"].push_back(point3<D>(p));
  j["cells"] = mesh.cells;
  j["labels"] = mesh.labels;
  std::vector<std::int32_t> labels(mesh.labels);
  std::sort(labels.begin(), labels.end());
  labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
  // Gmsh physical tags (mesh_io.hpp): L >= 1 -> L, labels <= 0 above the largest.
  nlohmann::json tags = nlohmann::json::object();
  std::int32_t next = std::max(labels.empty() ? 0 : labels.back(), 0) + 1;
  for (const std::int32_t l : labels) tags[std::to_string(l)] = l >= 1 ? l : next++;
  j["physical_tags"] = tags;

  const bool surface_format = args.format == "stl" || args.format == "obj" || args.format == "ply";
  Result<void> r;
  if (args.interfaces) {
    const InterfaceMesh<D> s = extract_interfaces(mesh, 0);
    j["surface"] = facets_json<D, D>(s.points, s.facets, s.sides, surface_format);
    j["surface"]["kind"] = "interfaces";
    r = write_interfaces(s, args.output, o);
  } else {
    if (surface_format) {
      if constexpr (D == 3) {
        const InterfaceMesh<3> s = extract_interfaces(mesh, 0);
        j["surface"] = facets_json<3, 3>(s.points, s.facets, s.sides, true);
        j["surface"]["kind"] = "interfaces";
      } else {
        std::vector<std::array<std::int32_t, 2>> keys;
        for (const auto l : mesh.labels) keys.push_back({l, l});
        j["surface"] = facets_json<2, 3>(mesh.points, mesh.cells, keys, true);
        j["surface"]["kind"] = "materials";
      }
    }
    r = write_mesh(mesh, args.output, o);
  }
  if (!r) throw std::runtime_error("write-sample: " + r.error());
  std::ofstream out(args.expect);
  out << j.dump(1) << "\n";
  if (!out) throw std::runtime_error("write-sample: cannot write " + args.expect);
  std::cout << "wrote " << args.output << " (" << mesh.points.size() << " points, " << mesh.cells.size()
            << " cells, " << labels.size() << " labels)\n";
}

Register reg([](CLI::App& app) {
  auto args = std::make_shared<Args>();
  auto* c = app.add_subcommand("write-sample", "Write a small known mesh and a JSON file describing it");
  c->add_option("--dim", args->dim, "2 or 3")->check(CLI::IsMember({2, 3}));
  c->add_option("--format", args->format, "vtu msh mesh inp stl obj ply")
      ->required()
      ->check(CLI::IsMember({"vtu", "msh", "mesh", "inp", "stl", "obj", "ply"}));
  c->add_option("--msh-version", args->msh_version, "41 or 22");
  c->add_flag("--binary", args->binary, "binary .msh");
  c->add_flag("--interfaces", args->interfaces, "write extract_interfaces(mesh) with write_interfaces");
  c->add_flag("--split", args->split, "split_interfaces");
  c->add_option("--label-shift", args->label_shift, "add this to every label (to get labels <= 0)");
  c->add_option("-o,--output", args->output, "mesh file")->required();
  c->add_option("--expect", args->expect, "JSON description to write")->required();
  c->callback([args] {
    const std::string ext = "." + args->format;
    if (args->output.size() < ext.size() || args->output.compare(args->output.size() - ext.size(), ext.size(), ext) != 0)
      throw std::runtime_error("write-sample: -o must end in " + ext);
    if (args->dim == 3) run<3>(*args, sample3());
    else run<2>(*args, sample2());
  });
});

}  // namespace
}  // namespace hord::testtool
