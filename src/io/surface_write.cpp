// Surface writers: binary STL, Wavefront OBJ, binary PLY (conventions in
// mesh_io.hpp). Facets are grouped by label pair (or by material for the
// triangles of a 2D mesh), groups in sorted order, and each file holds only
// the points its facets use.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "io/mesh_io_impl.hpp"
#include "io/text_scan.hpp"

namespace hord::io {

namespace {

// Facets with K vertices, grouped: group g is facets[begin[g] .. begin[g+1]).
template <std::size_t K>
struct FacetSet {
  std::vector<Vec<3>> points;
  std::vector<std::array<std::int32_t, K>> facets;
  std::vector<std::array<std::int32_t, 2>> keys;  // label pair, or {material, material}
  std::vector<std::size_t> begin;
  bool materials = false;
};

template <int D>
std::vector<Vec<3>> points3(const std::vector<Vec<D>>& p) {
  std::vector<Vec<3>> out(p.size(), Vec<3>{0, 0, 0});
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int a = 0; a < D; ++a) out[i][static_cast<std::size_t>(a)] = p[i][a];
  return out;
}

// Stable grouping of facets by key.
template <std::size_t K>
void group(FacetSet<K>& s, const std::vector<std::array<std::int32_t, K>>& facets,
           const std::vector<std::array<std::int32_t, 2>>& keys) {
  s.keys = keys;
  std::sort(s.keys.begin(), s.keys.end());
  s.keys.erase(std::unique(s.keys.begin(), s.keys.end()), s.keys.end());
  std::vector<std::size_t> g(facets.size());
  s.begin.assign(s.keys.size() + 1, 0);
  for (std::size_t i = 0; i < facets.size(); ++i) {
    g[i] = static_cast<std::size_t>(std::lower_bound(s.keys.begin(), s.keys.end(), keys[i]) - s.keys.begin());
    ++s.begin[g[i] + 1];
  }
  for (std::size_t k = 0; k < s.keys.size(); ++k) s.begin[k + 1] += s.begin[k];
  std::vector<std::size_t> next(s.begin.begin(), s.begin.end() - 1);
  s.facets.resize(facets.size());
  for (std::size_t i = 0; i < facets.size(); ++i) s.facets[next[g[i]]++] = facets[i];
}

std::string group_name(const std::array<std::int32_t, 2>& key, bool materials) {
  return materials ? fmt::format("material_{}", key[0]) : fmt::format("interface_{}_{}", key[0], key[1]);
}

std::string split_path(const std::string& path, const std::array<std::int32_t, 2>& key, bool materials) {
  const std::filesystem::path p(path);
  std::string stem = path.substr(0, path.size() - p.extension().string().size());
  const std::string suffix = materials ? fmt::format("_{}", key[0]) : fmt::format("_{}_{}", key[0], key[1]);
  return stem + suffix + p.extension().string();
}

// Facets of groups [g0, g1) with their points renumbered to the used ones.
template <std::size_t K>
struct Part {
  std::vector<std::int32_t> remap;
  std::vector<std::int32_t> ids;  // new -> old
};
template <std::size_t K>
Part<K> part_points(const FacetSet<K>& s, std::size_t g0, std::size_t g1) {
  Part<K> part;
  part.remap.assign(s.points.size(), -1);
  for (std::size_t i = s.begin[g0]; i < s.begin[g1]; ++i)
    for (const std::int32_t v : s.facets[i]) part.remap[static_cast<std::size_t>(v)] = 0;
  for (std::size_t i = 0; i < part.remap.size(); ++i)
    if (part.remap[i] == 0) {
      part.remap[i] = static_cast<std::int32_t>(part.ids.size());
      part.ids.push_back(static_cast<std::int32_t>(i));
    }
  return part;
}

void write_stl(const FacetSet<3>& s, OutFile& f, std::size_t g0, std::size_t g1, bool split) {
  const std::size_t n = s.begin[g1] - s.begin[g0];
  if (n > 0xffffffffu) throw Failure("too many triangles for STL");
  if (!split && s.keys.size() > 65536)
    throw Failure(fmt::format("{} interfaces: the STL attribute word cannot index them (use split_interfaces)",
                              s.keys.size()));
  char header[80] = {};
  const std::string h = split ? fmt::format("hord {} {}", s.materials ? "triangles of" : "interface",
                                            group_name(s.keys[g0], s.materials))
                              : std::string(s.materials ? "hord triangles; attribute = index of material, sorted"
                                                        : "hord interfaces; attribute = index of label pair, sorted");
  std::memcpy(header, h.data(), std::min<std::size_t>(h.size(), 79));
  BufferedOut w(f);
  w.put(header);
  w.put(static_cast<std::uint32_t>(n));
  for (std::size_t g = g0; g < g1; ++g) {
    const auto attr = static_cast<std::uint16_t>(split ? 0 : g);
    for (std::size_t i = s.begin[g]; i < s.begin[g + 1]; ++i) {
      const auto& t = s.facets[i];
      const Vec<3>& a = s.points[static_cast<std::size_t>(t[0])];
      const Vec<3>& b = s.points[static_cast<std::size_t>(t[1])];
      const Vec<3>& c = s.points[static_cast<std::size_t>(t[2])];
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      double nrm[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
      const double len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
      for (double& x : nrm) x = len > 0 ? x / len : 0.0;
      float rec[12];
      for (int k = 0; k < 3; ++k) rec[k] = static_cast<float>(nrm[k]);
      for (int k = 0; k < 3; ++k) {
        rec[3 + k] = static_cast<float>(a[static_cast<std::size_t>(k)]);
        rec[6 + k] = static_cast<float>(b[static_cast<std::size_t>(k)]);
        rec[9 + k] = static_cast<float>(c[static_cast<std::size_t>(k)]);
      }
      w.put(rec);
      w.put(attr);
      w.maybe_flush();
    }
  }
  w.flush();
}

template <std::size_t K>
void write_obj(const FacetSet<K>& s, OutFile& f, std::size_t g0, std::size_t g1) {
  const Part<K> part = part_points(s, g0, g1);
  BufferedOut w(f);
  fmt::format_to(w.out(), "# hord {}: {} vertices, {} {}, {} groups\n",
                 s.materials ? "triangles per material" : "interfaces", part.ids.size(), s.begin[g1] - s.begin[g0],
                 K == 3 ? "faces" : "lines", g1 - g0);
  for (const std::int32_t id : part.ids) {
    const Vec<3>& p = s.points[static_cast<std::size_t>(id)];
    fmt::format_to(w.out(), FMT_COMPILE("v {} {} {}\n"), p[0], p[1], p[2]);
    w.maybe_flush();
  }
  for (std::size_t g = g0; g < g1; ++g) {
    fmt::format_to(w.out(), "g {}\n", group_name(s.keys[g], s.materials));
    for (std::size_t i = s.begin[g]; i < s.begin[g + 1]; ++i) {
      const auto& t = s.facets[i];
      auto r = [&](std::size_t k) { return part.remap[static_cast<std::size_t>(t[k])] + 1; };
      if constexpr (K == 3) fmt::format_to(w.out(), FMT_COMPILE("f {} {} {}\n"), r(0), r(1), r(2));
      else fmt::format_to(w.out(), FMT_COMPILE("l {} {}\n"), r(0), r(1));
      w.maybe_flush();
    }
  }
  w.flush();
}

template <std::size_t K>
void write_ply(const FacetSet<K>& s, OutFile& f, std::size_t g0, std::size_t g1) {
  const Part<K> part = part_points(s, g0, g1);
  const std::size_t n = s.begin[g1] - s.begin[g0];
  BufferedOut w(f);
  fmt::format_to(w.out(),
                 "ply\nformat binary_little_endian 1.0\ncomment hord {}\nelement vertex {}\n"
                 "property double x\nproperty double y\nproperty double z\n",
                 s.materials ? "triangles per material" : "interfaces", part.ids.size());
  if constexpr (K == 3) fmt::format_to(w.out(), "element face {}\nproperty list uchar int vertex_indices\n", n);
  else fmt::format_to(w.out(), "element edge {}\nproperty int vertex1\nproperty int vertex2\n", n);
  w.print(s.materials ? "property int material\n" : "property int label_a\nproperty int label_b\n");
  w.print("end_header\n");
  for (const std::int32_t id : part.ids) {
    w.put(s.points[static_cast<std::size_t>(id)]);
    w.maybe_flush();
  }
  for (std::size_t g = g0; g < g1; ++g) {
    for (std::size_t i = s.begin[g]; i < s.begin[g + 1]; ++i) {
      if constexpr (K == 3) w.put(std::uint8_t{3});
      for (const std::int32_t v : s.facets[i]) w.put(part.remap[static_cast<std::size_t>(v)]);
      w.put(s.keys[g][0]);
      if (!s.materials) w.put(s.keys[g][1]);
      w.maybe_flush();
    }
  }
  w.flush();
}

template <std::size_t K>
void write_part(const FacetSet<K>& s, const std::string& tmp, MeshFormat format, std::size_t g0, std::size_t g1,
                bool split) {
  OutFile f(tmp);
  if (format == MeshFormat::Obj) {
    write_obj(s, f, g0, g1);
  } else if (format == MeshFormat::Ply) {
    write_ply(s, f, g0, g1);
  } else if constexpr (K == 3) {
    write_stl(s, f, g0, g1, split);
  }
  f.close();
}

template <std::size_t K>
Result<void> write_set(const FacetSet<K>& s, const std::string& path, MeshFormat format,
                       const MeshWriteOptions& options) {
  if (format == MeshFormat::Stl && K != 3)
    return Error{path + ": STL holds triangles only; 2D interfaces (segments) need .obj, .ply or .vtu"};
  const std::size_t ng = s.keys.size();
  if (!options.split_interfaces)
    return write_atomically(path, [&](const std::string& tmp) -> Result<void> {
      write_part(s, tmp, format, 0, ng, false);
      return {};
    });
  if (ng == 0) return Error{path + ": no interfaces to write (split_interfaces makes one file per interface)"};
  std::vector<std::string> written;
  for (std::size_t g = 0; g < ng; ++g) {
    const std::string p = split_path(path, s.keys[g], s.materials);
    Result<void> r = write_atomically(p, [&](const std::string& tmp) -> Result<void> {
      write_part(s, tmp, format, g, g + 1, true);
      return {};
    });
    if (!r) {  // all or nothing: remove the files of this call
      for (const auto& w : written) {
        std::error_code ec;
        std::filesystem::remove(w, ec);
      }
      return r;
    }
    written.push_back(p);
  }
  return {};
}

}  // namespace

template <int D>
Result<void> write_interface_surface(const InterfaceMesh<D>& surface, const std::string& path, MeshFormat format,
                                     const MeshWriteOptions& options) {
  if (format == MeshFormat::Stl && D != 3)
    return Error{path + ": STL holds triangles only; 2D interfaces (segments) need .obj, .ply or .vtu"};
  return catch_failure(path, [&]() -> Result<void> {
    FacetSet<static_cast<std::size_t>(D)> s;
    s.points = points3<D>(surface.points);
    group(s, surface.facets, surface.sides);
    return write_set(s, path, format, options);
  });
}

Result<void> write_material_surface(const Mesh<2>& mesh, const std::string& path, MeshFormat format,
                                    const MeshWriteOptions& options) {
  return catch_failure(path, [&]() -> Result<void> {
    FacetSet<3> s;
    s.materials = true;
    s.points = points3<2>(mesh.points);
    std::vector<std::array<std::int32_t, 2>> keys(mesh.labels.size());
    for (std::size_t i = 0; i < keys.size(); ++i) keys[i] = {mesh.labels[i], mesh.labels[i]};
    group(s, mesh.cells, keys);
    return write_set(s, path, format, options);
  });
}

template Result<void> write_interface_surface<2>(const InterfaceMesh<2>&, const std::string&, MeshFormat,
                                                 const MeshWriteOptions&);
template Result<void> write_interface_surface<3>(const InterfaceMesh<3>&, const std::string&, MeshFormat,
                                                 const MeshWriteOptions&);

}  // namespace hord::io
