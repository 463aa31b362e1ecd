// Mesh format dispatch: extension -> format, input validation for writers,
// and the common tail of every reader (3D or 2D, index checks).
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <optional>

#include "hord/mesh_io.hpp"
#include "io/mesh_io_impl.hpp"
#include "io/text_scan.hpp"

namespace hord {

namespace io {

MappedFile::MappedFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Failure(std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw Failure(std::string("cannot stat: ") + std::strerror(err));
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw Failure("is a directory");
  }
  size_ = static_cast<std::size_t>(st.st_size);
  if (S_ISREG(st.st_mode) && size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p != MAP_FAILED) {
      ::madvise(p, size_, MADV_SEQUENTIAL);
      data_ = static_cast<const char*>(p);
      mapped_ = true;
    }
  }
  if (!mapped_) {  // pipes, special files, or mmap refused: read it all
    fallback_.clear();
    char buf[1 << 16];
    for (;;) {
      const ssize_t r = ::read(fd, buf, sizeof buf);
      if (r < 0) {
        if (errno == EINTR) continue;
        const int err = errno;
        ::close(fd);
        throw Failure(std::string("read failed: ") + std::strerror(err));
      }
      if (r == 0) break;
      fallback_.append(buf, static_cast<std::size_t>(r));
    }
    data_ = fallback_.data();
    size_ = fallback_.size();
  }
  ::close(fd);
}

MappedFile::~MappedFile() {
  if (mapped_) ::munmap(const_cast<char*>(data_), size_);
}

LabelBlocks group_by_label(const std::vector<std::int32_t>& labels) {
  LabelBlocks b;
  std::vector<std::int32_t> block_of(labels.size());
  const auto [lo_it, hi_it] = std::minmax_element(labels.begin(), labels.end());
  const std::int64_t lo = labels.empty() ? 0 : *lo_it, hi = labels.empty() ? 0 : *hi_it;
  if (!labels.empty() && hi - lo < std::int64_t(1) << 20) {
    // The usual small label range: a direct table, no sorting.
    std::vector<std::int32_t> table(static_cast<std::size_t>(hi - lo + 1), -1);
    for (const std::int32_t l : labels) table[static_cast<std::size_t>(l - lo)] = 0;
    for (std::size_t i = 0; i < table.size(); ++i)
      if (table[i] == 0) {
        table[i] = static_cast<std::int32_t>(b.labels.size());
        b.labels.push_back(static_cast<std::int32_t>(lo + static_cast<std::int64_t>(i)));
      }
    for (std::size_t c = 0; c < labels.size(); ++c) block_of[c] = table[static_cast<std::size_t>(labels[c] - lo)];
  } else {
    b.labels = labels;
    std::sort(b.labels.begin(), b.labels.end());
    b.labels.erase(std::unique(b.labels.begin(), b.labels.end()), b.labels.end());
    for (std::size_t c = 0; c < labels.size(); ++c)
      block_of[c] = static_cast<std::int32_t>(std::lower_bound(b.labels.begin(), b.labels.end(), labels[c]) -
                                              b.labels.begin());
  }
  const std::size_t k = b.labels.size();
  b.begin.assign(k + 1, 0);
  for (const std::int32_t x : block_of) ++b.begin[static_cast<std::size_t>(x) + 1];
  for (std::size_t i = 0; i < k; ++i) b.begin[i + 1] += b.begin[i];
  std::vector<std::size_t> next(b.begin.begin(), b.begin.end() - 1);
  b.order.resize(labels.size());
  for (std::size_t c = 0; c < labels.size(); ++c)
    b.order[next[static_cast<std::size_t>(block_of[c])]++] = static_cast<std::int32_t>(c);
  return b;
}

namespace {

std::string lower_extension(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string ext = path.substr(dot);
  for (char& c : ext)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return ext;
}

template <int D>
std::string check_points(const std::vector<Vec<D>>& points) {
  if (points.size() > static_cast<std::size_t>(INT32_MAX)) return fmt::format("too many points ({})", points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int a = 0; a < D; ++a)
      if (!std::isfinite(points[i][a])) return fmt::format("point {} has a non-finite coordinate", i);
  return {};
}

template <std::size_t K>
std::string check_indices(const std::vector<std::array<std::int32_t, K>>& cells, std::size_t num_points,
                          const char* what) {
  if (cells.size() >= static_cast<std::size_t>(INT32_MAX)) return fmt::format("too many {}s ({})", what, cells.size());
  const auto n = static_cast<std::int64_t>(num_points);
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (const std::int32_t v : cells[c])
      if (v < 0 || v >= n)
        return fmt::format("{} {} refers to point {}, but there are {} points", what, c, v, num_points);
  return {};
}

template <int D>
std::string check_mesh(const Mesh<D>& mesh) {
  if (mesh.labels.size() != mesh.cells.size())
    return fmt::format("{} labels for {} cells", mesh.labels.size(), mesh.cells.size());
  std::string e = check_points<D>(mesh.points);
  if (e.empty()) e = check_indices(mesh.cells, mesh.points.size(), "cell");
  return e;
}

template <int D>
std::string check_surface(const InterfaceMesh<D>& s) {
  if (s.sides.size() != s.facets.size())
    return fmt::format("{} label pairs for {} facets", s.sides.size(), s.facets.size());
  std::string e = check_points<D>(s.points);
  if (e.empty()) e = check_indices(s.facets, s.points.size(), "facet");
  return e;
}

std::string check_options(const MeshWriteOptions& o) {
  if (o.msh_version != 41 && o.msh_version != 22)
    return fmt::format("unsupported msh_version {} (use 41 or 22)", o.msh_version);
  return {};
}

template <std::size_t K>
void check_cell_indices(const std::vector<std::array<std::int32_t, K>>& cells, std::size_t n) {
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (const std::int32_t v : cells[c])
      if (v < 0 || static_cast<std::size_t>(v) >= n)
        throw Failure(fmt::format("cell {} refers to point {} of {}", c, static_cast<std::int64_t>(v) + 1, n));
}

AnyMesh finish(io::RawMesh&& raw, const MeshReadOptions& options, MeshReadInfo* info) {
  std::size_t ignored = raw.ignored;
  if (!raw.tets.empty()) {
    check_cell_indices(raw.tets, raw.points.size());
    ignored += raw.tris.size();
    Mesh<3> m;
    m.points = std::move(raw.points);
    m.cells = std::move(raw.tets);
    m.labels = std::move(raw.tet_labels);
    if (info) *info = {ignored, raw.label_source, raw.format};
    return m;
  }
  if (raw.tris.empty())
    throw Failure(fmt::format("no tetrahedra or triangles ({} cells of other types)", ignored));
  if (!options.allow_2d)
    throw Failure(fmt::format("no tetrahedra ({} triangles; 2D meshes not allowed here)", raw.tris.size()));
  check_cell_indices(raw.tris, raw.points.size());
  for (const auto& p : raw.points)
    if (p[2] != 0.0)
      throw Failure(fmt::format("surface mesh, not a volume mesh: {} triangles, no tetrahedra, and z is not 0",
                                raw.tris.size()));
  Mesh<2> m;
  m.points.resize(raw.points.size());
  for (std::size_t i = 0; i < raw.points.size(); ++i) m.points[i] = {raw.points[i][0], raw.points[i][1]};
  m.cells = std::move(raw.tris);
  m.labels = std::move(raw.tri_labels);
  if (info) *info = {ignored, raw.label_source, raw.format};
  return m;
}

}  // namespace

AnyMesh read_mesh_bytes(std::string_view data, MeshFormat format, const MeshReadOptions& options, MeshReadInfo* info) {
  if (data.empty()) throw Failure("empty file");
  RawMesh raw;
  switch (format) {
    case MeshFormat::Vtu: raw = read_vtu(data, options); break;
    case MeshFormat::Msh: raw = read_msh(data, options); break;
    case MeshFormat::Medit: raw = read_medit(data, options); break;
    default: throw Failure(fmt::format("reading {} files is not supported", format_name(format)));
  }
  return finish(std::move(raw), options, info);
}

}  // namespace io

Result<MeshFormat> mesh_format_from_path(const std::string& path) {
  const std::string ext = io::lower_extension(path);
  if (ext == ".vtu") return MeshFormat::Vtu;
  if (ext == ".msh") return MeshFormat::Msh;
  if (ext == ".mesh") return MeshFormat::Medit;
  if (ext == ".inp") return MeshFormat::Abaqus;
  if (ext == ".stl") return MeshFormat::Stl;
  if (ext == ".obj") return MeshFormat::Obj;
  if (ext == ".ply") return MeshFormat::Ply;
  if (ext == ".xdmf") return MeshFormat::Xdmf;
  if (ext == ".meshb") return Error{path + ": binary Medit (.meshb) is not supported; use .mesh"};
  if (ext.empty()) return Error{path + ": no file extension (expected .vtu .msh .mesh .inp .stl .obj .ply .xdmf)"};
  return Error{path + ": unknown mesh format '" + ext + "' (expected .vtu .msh .mesh .inp .stl .obj .ply .xdmf)"};
}

const char* format_name(MeshFormat f) {
  switch (f) {
    case MeshFormat::Vtu: return "vtu";
    case MeshFormat::Msh: return "msh";
    case MeshFormat::Medit: return "medit";
    case MeshFormat::Abaqus: return "abaqus";
    case MeshFormat::Stl: return "stl";
    case MeshFormat::Obj: return "obj";
    case MeshFormat::Ply: return "ply";
    case MeshFormat::Xdmf: return "xdmf";
  }
  return "?";
}

template <int D>
Result<void> write_mesh(const Mesh<D>& mesh, const std::string& path, const MeshWriteOptions& options) {
  auto format = mesh_format_from_path(path);
  if (!format) return Error{format.error()};
  if (std::string e = io::check_options(options); !e.empty()) return Error{path + ": " + e};
  if (std::string e = io::check_mesh(mesh); !e.empty()) return Error{path + ": invalid mesh: " + e};
  // Facet tags for the formats that carry them.
  std::optional<FacetTags<D>> tags;
  const bool tagged_format = *format == MeshFormat::Vtu || *format == MeshFormat::Msh ||
                             *format == MeshFormat::Medit || *format == MeshFormat::Xdmf;
  if (options.write_facets && tagged_format) {
    auto t = catch_failure(path, [&] { return facet_tags(mesh, options.outside_label); });
    if (!t) return Error{t.error()};
    tags = std::move(*t);
  }
  const FacetTags<D>* ft = tags ? &*tags : nullptr;
  switch (*format) {
    case MeshFormat::Vtu:
      if (!ft)
        return write_atomically(path, [&](const std::string& tmp) -> Result<void> {
          io::write_vtu<D>(mesh, tmp);
          return {};
        });
      // Two files: the facets file is renamed into place first, then the mesh.
      return write_atomically(path, [&](const std::string& tmp) -> Result<void> {
        io::write_vtu<D>(mesh, tmp);
        return write_atomically(facets_vtu_path(path), [&](const std::string& tmp_facets) -> Result<void> {
          io::write_vtu_facets<D>(mesh, *ft, tmp_facets);
          return {};
        });
      });
    case MeshFormat::Xdmf: {
      // The HDF5 file is renamed into place first, so an .xdmf never refers
      // to a missing or partial .h5.
      const std::string h5 = xdmf_h5_path(path);
      const std::size_t slash = h5.find_last_of('/');
      const std::string h5_name = slash == std::string::npos ? h5 : h5.substr(slash + 1);
      return write_atomically(path, [&](const std::string& tmp) -> Result<void> {
        io::write_xdmf_text<D>(mesh, ft, h5_name, tmp);
        return write_atomically(h5, [&](const std::string& tmp_h5) -> Result<void> {
          io::write_xdmf_h5<D>(mesh, ft, tmp_h5);
          return {};
        });
      });
    }
    case MeshFormat::Msh:
      return write_atomically(path, [&](const std::string& tmp) -> Result<void> {
        io::write_msh<D>(mesh, ft, tmp, options);
        return {};
      });
    case MeshFormat::Medit:
      return write_atomically(path, [&](const std::string& tmp) -> Result<void> {
        io::write_medit<D>(mesh, ft, tmp);
        return {};
      });
    case MeshFormat::Abaqus:
      return write_atomically(path, [&](const std::string& tmp) -> Result<void> {
        io::write_abaqus<D>(mesh, tmp);
        return {};
      });
    case MeshFormat::Stl:
    case MeshFormat::Obj:
    case MeshFormat::Ply:
      if constexpr (D == 3) {
        auto surface = catch_failure(path, [&] { return extract_interfaces(mesh, options.outside_label); });
        if (!surface) return Error{surface.error()};
        return io::write_interface_surface<3>(*surface, path, *format, options);
      } else {
        return io::write_material_surface(mesh, path, *format, options);
      }
  }
  return Error{path + ": unknown format"};
}

template <int D>
Result<void> write_interfaces(const InterfaceMesh<D>& surface, const std::string& path,
                              const MeshWriteOptions& options) {
  auto format = mesh_format_from_path(path);
  if (!format) return Error{format.error()};
  if (std::string e = io::check_surface(surface); !e.empty()) return Error{path + ": invalid interface mesh: " + e};
  switch (*format) {
    case MeshFormat::Vtu:
      return write_atomically(path, [&](const std::string& tmp) -> Result<void> {
        io::write_vtu<D>(surface, tmp);
        return {};
      });
    case MeshFormat::Stl:
    case MeshFormat::Obj:
    case MeshFormat::Ply:
      return io::write_interface_surface<D>(surface, path, *format, options);
    default:
      return Error{path + ": interfaces can only be written as .stl .obj .ply or .vtu, not ." +
                   format_name(*format)};
  }
}

Result<AnyMesh> read_mesh(const std::string& path, const MeshReadOptions& options, MeshReadInfo* info) {
  auto format = mesh_format_from_path(path);
  if (!format) return Error{format.error()};
  if (*format != MeshFormat::Vtu && *format != MeshFormat::Msh && *format != MeshFormat::Medit)
    return Error{path + ": reading " + std::string(format_name(*format)) +
                 " files is not supported (readable: .vtu .msh .mesh)"};
  return catch_failure(path, [&]() -> AnyMesh {
    const io::MappedFile file(path);
    return io::read_mesh_bytes(file.view(), *format, options, info);
  });
}

template Result<void> write_mesh<2>(const Mesh<2>&, const std::string&, const MeshWriteOptions&);
template Result<void> write_mesh<3>(const Mesh<3>&, const std::string&, const MeshWriteOptions&);
template Result<void> write_interfaces<2>(const InterfaceMesh<2>&, const std::string&, const MeshWriteOptions&);
template Result<void> write_interfaces<3>(const InterfaceMesh<3>&, const std::string&, const MeshWriteOptions&);

}  // namespace hord
