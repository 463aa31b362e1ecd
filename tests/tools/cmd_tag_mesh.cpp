// `hord_testtool tag-mesh IN -o OUT [--json TAGS.json]`: reads any mesh hord
// reads (e.g. CGAL Mesh_3's Medit output), writes it with facet tags
// (MeshWriteOptions::write_facets) in the format of OUT (.xdmf for dolfinx),
// and lists the tags as hord mesh's report does (tag, name, materials,
// facets). Used by docs/fe_example.py to give CGAL's mesh the same tagged
// boundaries as hord's.
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "hord/mesh_io.hpp"
#include "testtool.hpp"

namespace hord::testtool {
namespace {

struct Args {
  std::string input, output, json;
  int background = 0;
  int msh_version = 41;
  bool msh_binary = false;
};

template <int D>
void run(const Mesh<D>& m, const Args& a) {
  MeshWriteOptions o;
  o.write_facets = true;
  o.outside_label = a.background;
  o.msh_version = a.msh_version;
  o.msh_binary = a.msh_binary;
  auto w = write_mesh(m, a.output, o);
  if (!w) throw std::runtime_error("tag-mesh: " + w.error());
  const FacetTags<D> ft = facet_tags(m, a.background);
  nlohmann::json j;
  j["background"] = a.background;
  j["total_facets"] = ft.facets.size();
  j["tags"] = nlohmann::json::array();
  for (std::size_t t = 0; t < ft.pairs.size(); ++t)
    j["tags"].push_back({{"tag", t + 1},
                         {"name", facet_tag_name(ft.pairs[t], a.background)},
                         {"materials", {ft.pairs[t][0], ft.pairs[t][1]}},
                         {"facets", ft.begin[t + 1] - ft.begin[t]}});
  if (!a.json.empty()) {
    std::ofstream out(a.json);
    out << j.dump(1) << "\n";
    if (!out) throw std::runtime_error("tag-mesh: cannot write " + a.json);
  }
  std::cout << "wrote " << a.output << ": " << m.cells.size() << " cells, " << ft.facets.size() << " tagged facets in "
            << ft.pairs.size() << " tags\n";
}

Register reg([](CLI::App& app) {
  auto args = std::make_shared<Args>();
  auto* c = app.add_subcommand("tag-mesh", "Read a mesh and write it with tagged boundary facets");
  c->add_option("INPUT", args->input, "mesh file (.vtu .msh .mesh)")->required();
  c->add_option("-o,--output", args->output, "output (.xdmf .msh .mesh .vtu)")->required();
  c->add_option("--json", args->json, "write the tag list here");
  c->add_option("--background", args->background, "label of the outside");
  c->add_option("--msh-version", args->msh_version, "41 or 22");
  c->add_flag("--msh-binary", args->msh_binary, "binary .msh");
  c->callback([args] {
    auto r = read_mesh(args->input);
    if (!r) throw std::runtime_error("tag-mesh: " + r.error());
    std::visit([&](const auto& m) { run(m, *args); }, *r);
  });
});

}  // namespace
}  // namespace hord::testtool
