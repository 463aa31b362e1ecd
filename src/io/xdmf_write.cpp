// XDMF 3 + HDF5 writer in the layout dolfinx's XDMFFile reads (mesh_io.hpp):
// grids "mesh", "cell_tags" and (with facet tags) "facet_tags", each with its
// own Geometry pointing at the one geometry dataset, so that single-grid
// readers (meshio, ParaView) can open any of them. Datasets are written in
// blocks of rows (hyperslabs), so no full-size converted copy is made.
#include <hdf5.h>

#include <string_view>

#include "io/mesh_io_impl.hpp"
#include "io/text_scan.hpp"

namespace hord::io {

namespace {

// Owns one HDF5 handle; closes it with `close` (H5Fclose, H5Dclose, ...).
class H5Handle {
 public:
  H5Handle(hid_t id, herr_t (*closer)(hid_t), const std::string& what) : id_(id), close_(closer) {
    if (id_ < 0) throw Failure("HDF5: cannot " + what);
  }
  ~H5Handle() {
    if (id_ >= 0) close_(id_);
  }
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  hid_t get() const { return id_; }
  // Closes now and reports a failure (the file close is where HDF5 flushes).
  void close(const std::string& what) {
    const herr_t r = close_(id_);
    id_ = -1;
    if (r < 0) throw Failure("HDF5: cannot " + what);
  }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

template <class T>
hid_t memory_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_NATIVE_DOUBLE;
  else if constexpr (std::is_same_v<T, std::int64_t>) return H5T_NATIVE_INT64;
  else return H5T_NATIVE_INT32;
}
template <class T>
hid_t file_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_IEEE_F64LE;
  else if constexpr (std::is_same_v<T, std::int64_t>) return H5T_STD_I64LE;
  else return H5T_STD_I32LE;
}

// Dataset `name` (intermediate groups created) of rows x cols values of T,
// value (i, j) = get(i, j), written in blocks of rows.
template <class T, class Get>
void write_dataset(hid_t file, const char* name, std::size_t rows, std::size_t cols, Get&& get) {
  const hsize_t dims[2] = {rows, cols};
  H5Handle space(H5Screate_simple(2, dims, nullptr), H5Sclose, std::string("create the dataspace of ") + name);
  H5Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "create a property list");
  if (H5Pset_create_intermediate_group(lcpl.get(), 1) < 0) throw Failure("HDF5: cannot set a property");
  H5Handle ds(H5Dcreate2(file, name, file_type<T>(), space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
              std::string("create dataset ") + name);
  const std::size_t block = std::max<std::size_t>(1, (std::size_t(1) << 16) / std::max<std::size_t>(cols, 1));
  std::vector<T> buf;
  for (std::size_t b = 0; b < rows; b += block) {
    const std::size_t m = std::min(block, rows - b);
    buf.resize(m * cols);
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = 0; j < cols; ++j) buf[i * cols + j] = get(b + i, j);
    const hsize_t start[2] = {b, 0}, count[2] = {m, cols};
    if (H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr) < 0)
      throw Failure(std::string("HDF5: cannot select rows of ") + name);
    H5Handle mem(H5Screate_simple(2, count, nullptr), H5Sclose, "create a memory dataspace");
    if (H5Dwrite(ds.get(), memory_type<T>(), mem.get(), space.get(), H5P_DEFAULT, buf.data()) < 0)
      throw Failure(std::string("HDF5: cannot write ") + name);
  }
  ds.close(std::string("close dataset ") + name);
}

std::string xml_escape(std::string_view s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

template <int D>
constexpr const char* cell_topology() {
  return D == 3 ? "Tetrahedron" : "Triangle";
}
template <int D>
constexpr const char* facet_topology() {
  return D == 3 ? "Triangle" : "Polyline";
}

}  // namespace

template <int D>
void write_xdmf_h5(const Mesh<D>& mesh, const FacetTags<D>* ft, const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors come back as values, not printed
  H5Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "create the file");
  write_dataset<double>(file.get(), "/Mesh/mesh/geometry", mesh.points.size(), D,
                        [&](std::size_t i, std::size_t a) { return mesh.points[i][a]; });
  write_dataset<std::int64_t>(file.get(), "/Mesh/mesh/topology", mesh.cells.size(), D + 1,
                              [&](std::size_t i, std::size_t k) { return std::int64_t(mesh.cells[i][k]); });
  write_dataset<std::int32_t>(file.get(), "/MeshTags/cell_tags/Values", mesh.labels.size(), 1,
                              [&](std::size_t i, std::size_t) { return mesh.labels[i]; });
  if (ft) {
    write_dataset<std::int64_t>(file.get(), "/MeshTags/facet_tags/topology", ft->facets.size(), D,
                                [&](std::size_t i, std::size_t k) { return std::int64_t(ft->facets[i][k]); });
    write_dataset<std::int32_t>(file.get(), "/MeshTags/facet_tags/Values", ft->tags.size(), 1,
                                [&](std::size_t i, std::size_t) { return ft->tags[i]; });
  }
  file.close("write the file (disk full?)");
}

template <int D>
void write_xdmf_text(const Mesh<D>& mesh, const FacetTags<D>* ft, const std::string& h5_name,
                     const std::string& path) {
  const std::string h5 = xml_escape(h5_name);
  const std::size_t np = mesh.points.size(), nc = mesh.cells.size();
  fmt::memory_buffer x;
  auto o = std::back_inserter(x);
  const std::string geometry =
      fmt::format("      <Geometry GeometryType=\"{}\">\n"
                  "        <DataItem Dimensions=\"{} {}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
                  "{}:/Mesh/mesh/geometry</DataItem>\n"
                  "      </Geometry>\n",
                  D == 3 ? "XYZ" : "XY", np, D, h5);
  const std::string cell_topo =
      fmt::format("      <Topology TopologyType=\"{}\" NumberOfElements=\"{}\" NodesPerElement=\"{}\">\n"
                  "        <DataItem Dimensions=\"{} {}\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">"
                  "{}:/Mesh/mesh/topology</DataItem>\n"
                  "      </Topology>\n",
                  cell_topology<D>(), nc, D + 1, nc, D + 1, h5);
  fmt::format_to(o,
                 "<?xml version=\"1.0\"?>\n"
                 "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
                 "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
                 "  <Domain>\n"
                 "    <Grid Name=\"mesh\" GridType=\"Uniform\">\n{}{}    </Grid>\n",
                 cell_topo, geometry);
  fmt::format_to(o,
                 "    <Grid Name=\"cell_tags\" GridType=\"Uniform\">\n{}{}"
                 "      <Attribute Name=\"cell_tags\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
                 "        <DataItem Dimensions=\"{} 1\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">"
                 "{}:/MeshTags/cell_tags/Values</DataItem>\n"
                 "      </Attribute>\n"
                 "    </Grid>\n",
                 cell_topo, geometry, nc, h5);
  if (ft) {
    const std::size_t nf = ft->facets.size();
    fmt::format_to(o,
                   "    <Grid Name=\"facet_tags\" GridType=\"Uniform\">\n"
                   "      <Topology TopologyType=\"{}\" NumberOfElements=\"{}\" NodesPerElement=\"{}\">\n"
                   "        <DataItem Dimensions=\"{} {}\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">"
                   "{}:/MeshTags/facet_tags/topology</DataItem>\n"
                   "      </Topology>\n{}"
                   "      <Attribute Name=\"facet_tags\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
                   "        <DataItem Dimensions=\"{} 1\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">"
                   "{}:/MeshTags/facet_tags/Values</DataItem>\n"
                   "      </Attribute>\n"
                   "    </Grid>\n",
                   facet_topology<D>(), nf, D, nf, D, h5, geometry, nf, h5);
  }
  fmt::format_to(o, "  </Domain>\n</Xdmf>\n");
  OutFile f(path);
  f.write(x.data(), x.size());
  f.close();
}

template void write_xdmf_h5<2>(const Mesh<2>&, const FacetTags<2>*, const std::string&);
template void write_xdmf_h5<3>(const Mesh<3>&, const FacetTags<3>*, const std::string&);
template void write_xdmf_text<2>(const Mesh<2>&, const FacetTags<2>*, const std::string&, const std::string&);
template void write_xdmf_text<3>(const Mesh<3>&, const FacetTags<3>*, const std::string&, const std::string&);

}  // namespace hord::io
