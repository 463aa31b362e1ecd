// Medit ASCII (.mesh): reader and writer. Reference of a cell = its label;
// vertices are written with reference 0; facet tags (optional) as Triangles
// (3D) or Edges (2D) with reference = facet tag. Coordinates use the shortest
// representation that reads back to the same double.
#include "io/mesh_io_impl.hpp"
#include "io/text_scan.hpp"

namespace hord::io {

namespace {

bool is_keyword(std::string_view t) {
  return !t.empty() && ((t[0] >= 'A' && t[0] <= 'Z') || (t[0] >= 'a' && t[0] <= 'z'));
}

// 1-based vertex index -> 0-based, checked against the vertices read so far
// (when they come first, as they do in practice) so the line is reported.
std::int32_t vertex_index(TextCursor& cur, std::int64_t num_vertices) {
  const std::size_t at = cur.pos();
  const auto v = cur.integer<std::int64_t>("a vertex index");
  if (v < 1 || v > std::int64_t(INT32_MAX) || (num_vertices >= 0 && v > num_vertices)) {
    cur.seek(at);
    cur.skip_space();
    if (num_vertices >= 0)
      cur.fail(fmt::format("vertex index {} out of range 1..{}", v, num_vertices));
    cur.fail(fmt::format("vertex index {} out of range", v));
  }
  return static_cast<std::int32_t>(v - 1);
}

std::int32_t reference(TextCursor& cur) {
  const auto r = cur.integer<std::int64_t>("a reference");
  if (r < INT32_MIN || r > INT32_MAX) cur.fail(fmt::format("reference {} out of range", r));
  return static_cast<std::int32_t>(r);
}

}  // namespace

RawMesh read_medit(std::string_view text, const MeshReadOptions& options) {
  if (!options.label_array.empty() && options.label_array != "medit:ref")
    throw Failure(fmt::format("label array \"{}\" does not exist in Medit files (only medit:ref)",
                              excerpt(options.label_array, 60)));
  RawMesh raw;
  raw.label_source = "medit:ref";
  TextCursor cur(text, 0, /*hash_comments=*/true);
  int dim = 0;
  std::int64_t version = 0;
  std::int64_t num_vertices = -1;
  bool seen_tets = false, seen_tris = false;
  while (!cur.at_end()) {
    const std::string_view kw = cur.token();
    if (!is_keyword(kw)) cur.fail(fmt::format("expected a Medit keyword, got \"{}\"", excerpt(kw)));
    if (iequals(kw, "MeshVersionFormatted")) {
      version = cur.integer<std::int64_t>("the mesh version");
      if (version < 0 || version > 4) cur.fail(fmt::format("unknown MeshVersionFormatted {}", version));
    } else if (iequals(kw, "Dimension")) {
      const auto d = cur.integer<std::int64_t>("the dimension");
      if (d != 2 && d != 3) cur.fail(fmt::format("Dimension {} (expected 2 or 3)", d));
      dim = static_cast<int>(d);
    } else if (iequals(kw, "Vertices")) {
      if (dim == 0) cur.fail("Vertices before Dimension");
      if (num_vertices >= 0) cur.fail("second Vertices section");
      const auto n = cur.integer<std::int64_t>("the number of vertices");
      if (n < 0) cur.fail(fmt::format("negative vertex count {}", n));
      if (n > INT32_MAX) cur.fail(fmt::format("vertex count {} is too large", n));
      // Each vertex takes at least dim + 1 numbers of two characters.
      check_count(static_cast<std::uint64_t>(n), std::uint64_t(dim + 1) * 2, cur.remaining(), "Vertices");
      raw.points.resize(static_cast<std::size_t>(n), Vec<3>{0, 0, 0});
      for (auto& p : raw.points) {
        for (int a = 0; a < dim; ++a) p[static_cast<std::size_t>(a)] = cur.real("a coordinate");
        (void)reference(cur);
      }
      num_vertices = n;
    } else if (iequals(kw, "Tetrahedra") || iequals(kw, "Triangles")) {
      const bool tet = iequals(kw, "Tetrahedra");
      if ((tet && seen_tets) || (!tet && seen_tris)) cur.fail(fmt::format("second {} section", kw));
      (tet ? seen_tets : seen_tris) = true;
      const auto n = cur.integer<std::int64_t>("the number of elements");
      if (n < 0) cur.fail(fmt::format("negative element count {}", n));
      const int nv = tet ? 4 : 3;
      check_count(static_cast<std::uint64_t>(n), std::uint64_t(nv + 1) * 2, cur.remaining(), tet ? "Tetrahedra" : "Triangles");
      if (tet) {
        raw.tets.resize(static_cast<std::size_t>(n));
        raw.tet_labels.resize(static_cast<std::size_t>(n));
        for (std::size_t i = 0; i < raw.tets.size(); ++i) {
          for (auto& v : raw.tets[i]) v = vertex_index(cur, num_vertices);
          raw.tet_labels[i] = reference(cur);
        }
      } else {
        raw.tris.resize(static_cast<std::size_t>(n));
        raw.tri_labels.resize(static_cast<std::size_t>(n));
        for (std::size_t i = 0; i < raw.tris.size(); ++i) {
          for (auto& v : raw.tris[i]) v = vertex_index(cur, num_vertices);
          raw.tri_labels[i] = reference(cur);
        }
      }
    } else if (iequals(kw, "End")) {
      break;
    } else {
      // Any other section (Edges, Corners, Normals, ...): its numbers up to the next keyword.
      while (!cur.at_end() && !is_keyword(cur.peek())) (void)cur.token();
    }
  }
  if (num_vertices < 0) throw Failure("no Vertices section");
  raw.format = fmt::format("medit ascii (MeshVersionFormatted {}, Dimension {})", version, dim);
  return raw;
}

template <int D>
void write_medit(const Mesh<D>& mesh, const FacetTags<D>* facets, const std::string& path) {
  OutFile f(path);
  BufferedOut w(f);
  fmt::format_to(w.out(), "MeshVersionFormatted 2\nDimension {}\n\nVertices\n{}\n", D, mesh.points.size());
  for (const auto& p : mesh.points) {
    if constexpr (D == 3) fmt::format_to(w.out(), FMT_COMPILE("{} {} {} 0\n"), p[0], p[1], p[2]);
    else fmt::format_to(w.out(), FMT_COMPILE("{} {} 0\n"), p[0], p[1]);
    w.maybe_flush();
  }
  fmt::format_to(w.out(), "\n{}\n{}\n", D == 3 ? "Tetrahedra" : "Triangles", mesh.cells.size());
  for (std::size_t c = 0; c < mesh.cells.size(); ++c) {
    const auto& v = mesh.cells[c];
    if constexpr (D == 3)
      fmt::format_to(w.out(), FMT_COMPILE("{} {} {} {} {}\n"), v[0] + 1, v[1] + 1, v[2] + 1, v[3] + 1,
                     mesh.labels[c]);
    else
      fmt::format_to(w.out(), FMT_COMPILE("{} {} {} {}\n"), v[0] + 1, v[1] + 1, v[2] + 1, mesh.labels[c]);
    w.maybe_flush();
  }
  if (facets) {
    fmt::format_to(w.out(), "\n{}\n{}\n", D == 3 ? "Triangles" : "Edges", facets->facets.size());
    for (std::size_t j = 0; j < facets->facets.size(); ++j) {
      const auto& v = facets->facets[j];
      if constexpr (D == 3)
        fmt::format_to(w.out(), FMT_COMPILE("{} {} {} {}\n"), v[0] + 1, v[1] + 1, v[2] + 1, facets->tags[j]);
      else
        fmt::format_to(w.out(), FMT_COMPILE("{} {} {}\n"), v[0] + 1, v[1] + 1, facets->tags[j]);
      w.maybe_flush();
    }
  }
  w.print("\nEnd\n");
  w.flush();
  f.close();
}

template void write_medit<2>(const Mesh<2>&, const FacetTags<2>*, const std::string&);
template void write_medit<3>(const Mesh<3>&, const FacetTags<3>*, const std::string&);

}  // namespace hord::io
