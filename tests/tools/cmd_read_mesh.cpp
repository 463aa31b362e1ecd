// `hord_testtool read-mesh FILE --json OUT`: dumps what read_mesh found (for
// the Python tests that compare against files written by meshio and VTK).
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "hord/mesh_io.hpp"
#include "testtool.hpp"

namespace hord::testtool {
namespace {

struct Args {
  std::string input, json, label_array;
  bool no_2d = false;
};

template <int D>
void dump(const Mesh<D>& m, nlohmann::json& j) {
  j["dim"] = D;
  j["points"] = nlohmann::json::array();
  for (const auto& p : m.points) {
    nlohmann::json q = nlohmann::json::array();
    for (int a = 0; a < 3; ++a) q.push_back(a < D ? p[a] : 0.0);
    j["points"].push_back(q);
  }
  j["cells"] = m.cells;
  j["labels"] = m.labels;
}

Register reg([](CLI::App& app) {
  auto args = std::make_shared<Args>();
  auto* c = app.add_subcommand("read-mesh", "Read a mesh with read_mesh and dump it as JSON");
  c->add_option("FILE", args->input, "mesh file")->required();
  c->add_option("--json", args->json, "output JSON")->required();
  c->add_option("--label-array", args->label_array, "MeshReadOptions::label_array");
  c->add_flag("--no-2d", args->no_2d, "allow_2d = false");
  c->callback([args] {
    MeshReadOptions o;
    o.label_array = args->label_array;
    o.allow_2d = !args->no_2d;
    MeshReadInfo info;
    auto r = read_mesh(args->input, o, &info);
    if (!r) throw std::runtime_error("read-mesh: " + r.error());
    nlohmann::json j;
    std::visit([&](const auto& m) { dump(m, j); }, *r);
    j["ignored_cells"] = info.ignored_cells;
    j["label_source"] = info.label_source;
    j["format"] = info.format;
    std::ofstream out(args->json);
    out << j.dump() << "\n";
    if (!out) throw std::runtime_error("read-mesh: cannot write " + args->json);
    std::cout << "read " << args->input << ": " << info.format << ", labels from " << info.label_source << "\n";
  });
});

}  // namespace
}  // namespace hord::testtool
