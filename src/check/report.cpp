// Check reports as JSON, as text for the terminal, and the angle histogram as SVG.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "hord/check.hpp"

namespace hord {

namespace {
using nlohmann::json;

json directed(const DirectedDistance& d, double voxel) {
  if (!d.defined) return json{{"defined", false}};
  if (d.infinite) return json{{"defined", true}, {"infinite", true}};
  return json{{"defined", true},
              {"lo_voxels", d.lo},
              {"hi_voxels", d.hi},
              {"lo_world", d.lo * voxel},
              {"hi_world", d.hi * voxel},
              {"where", d.where}};
}

json complex(const ComplexInvariants& c) { return json{{"components", c.components()}, {"euler", c.euler}}; }

json topology(const TopologyInvariants& t) {
  json m = json::array(), i = json::array();
  for (const auto& x : t.materials)
    m.push_back({{"label", x.label}, {"cells", x.cells}, {"region", complex(x.region)}, {"boundary", complex(x.boundary)}});
  for (const auto& x : t.interfaces)
    i.push_back({{"a", x.a}, {"b", x.b}, {"facets", x.facets}, {"complex", complex(x.complex)}});
  return json{{"background", t.background}, {"materials", m}, {"interfaces", i}};
}

std::string distance_text(const DirectedDistance& d) {
  if (!d.defined) return "n/a";
  if (d.infinite) return "inf";
  if (d.hi == d.lo) return fmt::format("{:.4f}", d.lo);
  return fmt::format("{:.4f}..{:.4f}", d.lo, d.hi);
}
}  // namespace

nlohmann::json to_json(const CheckReport& r) {
  json j;
  j["dimension"] = r.dim;
  j["reference"] = r.reference;
  const auto& v = r.validity;
  json vols = json::array();
  for (const auto& x : v.volumes) vols.push_back({{"label", x.label}, {"mesh", x.mesh}, {"image", x.image}});
  j["validity"] = {{"valid", v.valid()},
                   {"points", v.points},
                   {"cells", v.cells},
                   {"unused_points", v.unused_points},
                   {"inverted", v.inverted},
                   {"degenerate", v.degenerate},
                   {"repeated_vertex", v.repeated_vertex},
                   {"duplicate_cells", v.duplicate_cells},
                   {"nonmanifold_facets", v.nonmanifold_facets},
                   {"folded_facets", v.folded_facets},
                   {"boundary_facets", v.boundary_facets},
                   {"cracks", v.cracks},
                   {"boundary_intersections", v.boundary_intersections},
                   {"lattice_exact", v.lattice},
                   {"volumes", vols},
                   {"examples", v.examples}};
  const auto& q = r.quality;
  json pct = json::object(), below = json::object();
  for (const auto& [p, a] : q.percentiles) pct[fmt::format("p{:g}", p)] = a;
  for (const auto& [t, c] : q.cells_below) below[fmt::format("{:g}", t)] = c;
  j["quality"] = {{"kind", q.dihedral ? "dihedral" : "planar"},
                  {"min_angle", q.min_angle},
                  {"max_angle", q.max_angle},
                  {"angles", q.angles},
                  {"percentiles", pct},
                  {"cells_with_angle_below", below},
                  {"histogram_1deg", q.histogram}};
  const auto& e = r.edges;
  j["edges"] = {{"edges", e.edges},           {"min_voxels", e.min_voxels}, {"max_voxels", e.max_voxels},
                {"min_world", e.min_world},   {"max_world", e.max_world},   {"longest_from", e.longest_from},
                {"longest_to", e.longest_to}};
  if (r.fidelity_measured) {
    json mats = json::array();
    for (const auto& m : r.fidelity.materials)
      mats.push_back({{"label", m.label},
                      {"h_mesh_image", directed(m.mesh_to_image, r.fidelity.voxel)},
                      {"h_image_mesh", directed(m.image_to_mesh, r.fidelity.voxel)}});
    j["fidelity"] = {{"tolerance_voxels", r.fidelity.tolerance},
                     {"voxel_world_size", r.fidelity.voxel},
                     {"h_mesh_image", directed(r.fidelity.worst_mesh_to_image, r.fidelity.voxel)},
                     {"h_image_mesh", directed(r.fidelity.worst_image_to_mesh, r.fidelity.voxel)},
                     {"materials", mats}};
  }
  if (r.topology_measured)
    j["topology"] = {{"match", r.topology_mismatches.empty()},
                     {"mismatches", r.topology_mismatches},
                     {"image", topology(r.image_topology)},
                     {"mesh", topology(r.mesh_topology)}};
  json secs = json::object();
  for (const auto& [s, t] : r.seconds) secs[s] = t;
  j["seconds"] = secs;
  j["bounds_requested"] = r.bounds_requested;
  j["passed"] = r.passed();
  j["failures"] = r.failures;
  return j;
}

std::string to_text(const CheckReport& r) {
  std::string s;
  auto out = std::back_inserter(s);
  const auto& v = r.validity;
  fmt::format_to(out, "reference: {}\n", r.reference);
  fmt::format_to(out, "mesh: {} points, {} {}, {} boundary facets{}\n", v.points, v.cells,
                 r.dim == 3 ? "tetrahedra" : "triangles", v.boundary_facets,
                 v.lattice ? " (on the lattice: predicates exact)" : "");
  fmt::format_to(out, "validity: {}", v.valid() ? "valid" : "INVALID");
  fmt::format_to(out, " ({} inverted, {} degenerate, {} repeated-point, {} duplicate, {} shared by 3+, {} folded, {} cracks, {} "
                      "boundary intersections; {} unused points)\n",
                 v.inverted, v.degenerate, v.repeated_vertex, v.duplicate_cells, v.nonmanifold_facets, v.folded_facets,
                 v.cracks, v.boundary_intersections, v.unused_points);
  for (const auto& e : v.examples) fmt::format_to(out, "  {}\n", e);
  const auto& q = r.quality;
  fmt::format_to(out, "quality: {} angle min {:.3f}°, max {:.3f}°", q.dihedral ? "dihedral" : "planar", q.min_angle,
                 q.max_angle);
  for (const auto& [p, a] : q.percentiles)
    if (p == 1.0 || p == 50.0) fmt::format_to(out, ", p{:g} {:.1f}°", p, a);
  fmt::format_to(out, "; cells below");
  for (const auto& [t, c] : q.cells_below) fmt::format_to(out, " {:g}°: {}", t, c);
  fmt::format_to(out, "\n");
  fmt::format_to(out, "edges: {}, length {:.4f}..{:.4f} voxels ({:.4g}..{:.4g} world units)\n", r.edges.edges,
                 r.edges.min_voxels, r.edges.max_voxels, r.edges.min_world, r.edges.max_world);
  std::int64_t mismatch_vol = 0;
  (void)mismatch_vol;
  fmt::format_to(out, "volumes (mesh / image, world units):");
  int shown = 0;
  for (const auto& x : v.volumes) {
    if (shown++ == 8) {
      fmt::format_to(out, " ...");
      break;
    }
    fmt::format_to(out, " {}: {:.6g}/{:.6g}", x.label, x.mesh, x.image);
  }
  fmt::format_to(out, "\n");
  if (r.fidelity_measured) {
    const auto& f = r.fidelity;
    fmt::format_to(out, "fidelity (voxels of {:g}, bracket width <= {:g}): h(M,I) = {}, h(I,M) = {}\n", f.voxel,
                   f.tolerance, distance_text(f.worst_mesh_to_image), distance_text(f.worst_image_to_mesh));
    if (f.materials.size() <= 24)
      for (const auto& m : f.materials)
        fmt::format_to(out, "  material {:>5}: h(M,I) = {:<18} h(I,M) = {}\n", m.label, distance_text(m.mesh_to_image),
                       distance_text(m.image_to_mesh));
  }
  if (r.topology_measured) {
    if (r.topology_mismatches.empty()) {
      fmt::format_to(out, "topology: all invariants match ({} materials, {} interfaces)\n", r.image_topology.materials.size(),
                     r.image_topology.interfaces.size());
    } else {
      fmt::format_to(out, "topology: {} MISMATCHES\n", r.topology_mismatches.size());
      for (std::size_t i = 0; i < r.topology_mismatches.size() && i < 20; ++i)
        fmt::format_to(out, "  {}\n", r.topology_mismatches[i]);
      if (r.topology_mismatches.size() > 20) fmt::format_to(out, "  ... ({} more in --json)\n", r.topology_mismatches.size() - 20);
    }
  }
  fmt::format_to(out, "time:");
  for (const auto& [st, t] : r.seconds) fmt::format_to(out, " {} {:.2f}s", st, t);
  fmt::format_to(out, "\n");
  if (r.bounds_requested) {
    if (r.passed()) {
      fmt::format_to(out, "PASS: every requested bound and every invariant holds\n");
    } else {
      fmt::format_to(out, "FAIL:\n");
      for (std::size_t i = 0; i < r.failures.size() && i < 30; ++i) fmt::format_to(out, "  {}\n", r.failures[i]);
      if (r.failures.size() > 30) fmt::format_to(out, "  ... ({} more)\n", r.failures.size() - 30);
    }
  }
  return s;
}

std::string histogram_svg(const QualityReport& q) {
  const int W = 720, H = 300, left = 50, bottom = 40, top = 20;
  std::int64_t mx = 1;
  for (auto c : q.histogram) mx = std::max(mx, c);
  std::string s;
  auto out = std::back_inserter(s);
  fmt::format_to(out, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" font-size=\"11\">\n", W, H);
  fmt::format_to(out, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
  const double bw = (W - left - 10) / 180.0, ph = H - bottom - top;
  for (int i = 0; i < 180; ++i) {
    const double h = ph * static_cast<double>(q.histogram[static_cast<std::size_t>(i)]) / static_cast<double>(mx);
    if (h <= 0) continue;
    fmt::format_to(out, "<rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"#3b6ea8\"/>\n", left + i * bw,
                   top + ph - h, bw, h);
  }
  for (int d = 0; d <= 180; d += 30)
    fmt::format_to(out, "<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}°</text>\n", left + d * bw, H - bottom + 15, d);
  fmt::format_to(out, "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n", left, top + ph, W - 10, top + ph);
  fmt::format_to(out, "<text x=\"{}\" y=\"{}\">{} angles: min {:.2f}°, max {:.2f}° (tallest bar {})</text>\n", left, top - 5,
                 q.dihedral ? "dihedral" : "planar", q.min_angle, q.max_angle, mx);
  fmt::format_to(out, "</svg>\n");
  return s;
}

}  // namespace hord
