// hord._hord: the C++ core behind the Python package `hord` (python/hord/,
// which holds the documented API and checks argument types). This file
// converts arrays, releases the GIL while meshing and checking, and turns
// the core's errors into ValueError with the CLI's one-line messages.
//
// Index order: a numpy array `labels` is indexed labels[i, j, k] like the
// image file (i along the first image axis). hord's LabelImage stores axis 0
// fastest, so a C-ordered (k fastest) array is transposed on the way in, and
// images come out as Fortran-ordered arrays (axis 0 fastest: no copy).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <tbb/global_control.h>
#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "hord/check.hpp"
#include "hord/image_io.hpp"
#include "hord/mesh_io.hpp"
#include "hord/mesher.hpp"
#include "hord/phantom.hpp"
#include "hord/select_labels.hpp"
#include "hord/slice.hpp"
#include "io/image_io_internal.hpp"  // the readers' value checks and messages

namespace py = pybind11;

namespace {

using namespace hord;

[[noreturn]] void raise_value(const std::string& message) { throw py::value_error(message); }

template <class T>
T value_or_raise(Result<T> r) {
  if (!r) raise_value(r.error());
  return std::move(r).value();
}

// ---------------------------------------------------------------- frames --

template <int D>
Frame<D> make_frame(const std::vector<double>& spacing, const std::vector<double>& origin,
                    const std::vector<double>& direction) {
  if (spacing.size() != D || origin.size() != D || direction.size() != D * D)
    raise_value("frame: spacing, origin and direction do not match the image's dimension");
  Frame<D> f;
  for (int a = 0; a < D; ++a) f.spacing[a] = spacing[a], f.origin[a] = origin[a];
  for (int k = 0; k < D * D; ++k) f.direction[k] = direction[k];
  return f;
}

template <int D>
py::tuple frame_tuple(const Frame<D>& f) {
  py::array_t<double> dir({D, D});
  auto d = dir.mutable_unchecked<2>();
  for (int r = 0; r < D; ++r)
    for (int c = 0; c < D; ++c) d(r, c) = f.direction[r * D + c];
  py::tuple sp(D), org(D);
  for (int a = 0; a < D; ++a) sp[a] = f.spacing[a], org[a] = f.origin[a];
  return py::make_tuple(sp, org, dir);
}

// ---------------------------------------------------------------- labels --

// Reads element [i, j, k] (any strides, native byte order) of type T into
// hord's order, checking every value as the image readers do.
template <int D, class T>
void copy_labels(const py::array& a, LabelImage<D>& im) {
  const auto* base = static_cast<const char*>(a.data());
  const std::vector<std::int64_t> dims(im.dims.begin(), im.dims.end());
  const py::ssize_t* st = a.strides();
  std::size_t n = 0;
  const auto take = [&](py::ssize_t offset) {
    T v;
    std::memcpy(&v, base + offset, sizeof(T));
    io::convert_to_labels(&v, 1, &im.labels[n], static_cast<std::int64_t>(n), dims);
    ++n;
  };
  if constexpr (D == 2) {
    for (py::ssize_t j = 0; j < im.dims[1]; ++j)
      for (py::ssize_t i = 0; i < im.dims[0]; ++i) take(i * st[0] + j * st[1]);
  } else {
    for (py::ssize_t k = 0; k < im.dims[2]; ++k)
      for (py::ssize_t j = 0; j < im.dims[1]; ++j)
        for (py::ssize_t i = 0; i < im.dims[0]; ++i) take(i * st[0] + j * st[1] + k * st[2]);
  }
}

template <int D>
LabelImage<D> image_from_array(const py::array& a, const Frame<D>& frame) {
  if (a.ndim() != D) raise_value(fmt::format("labels: a {}D array; a 2D or 3D label image is required", a.ndim()));
  LabelImage<D> im;
  im.frame = frame;
  std::vector<std::int64_t> dims;
  for (int ax = 0; ax < D; ++ax) dims.push_back(static_cast<std::int64_t>(a.shape(ax)));
  try {
    io::checked_voxel_count(dims, ImageReadOptions{}.max_voxels);
    for (int ax = 0; ax < D; ++ax) im.dims[ax] = dims[static_cast<std::size_t>(ax)];
    im.labels.resize(static_cast<std::size_t>(im.size()));
    const char kind = a.dtype().kind();
    const auto size = a.itemsize();
    if (kind == 'b' || (kind == 'u' && size == 1)) copy_labels<D, std::uint8_t>(a, im);
    else if (kind == 'u' && size == 2) copy_labels<D, std::uint16_t>(a, im);
    else if (kind == 'u' && size == 4) copy_labels<D, std::uint32_t>(a, im);
    else if (kind == 'u' && size == 8) copy_labels<D, std::uint64_t>(a, im);
    else if (kind == 'i' && size == 1) copy_labels<D, std::int8_t>(a, im);
    else if (kind == 'i' && size == 2) copy_labels<D, std::int16_t>(a, im);
    else if (kind == 'i' && size == 4) copy_labels<D, std::int32_t>(a, im);
    else if (kind == 'i' && size == 8) copy_labels<D, std::int64_t>(a, im);
    else throw py::type_error("labels: the array must hold integers (0..65535)");
  } catch (const Failure& e) {
    raise_value(std::string("labels: ") + e.what());
  }
  return im;
}

// A label image as a Fortran-ordered uint16 array indexed [i, j, k] (no copy).
template <int D>
py::array labels_array(LabelImage<D>&& im) {
  auto* owner = new std::vector<Label>(std::move(im.labels));
  py::capsule free_it(owner, [](void* p) { delete static_cast<std::vector<Label>*>(p); });
  std::vector<py::ssize_t> shape, strides;
  py::ssize_t stride = sizeof(Label);
  for (int a = 0; a < D; ++a) {
    shape.push_back(static_cast<py::ssize_t>(im.dims[a]));
    strides.push_back(stride);
    stride *= static_cast<py::ssize_t>(im.dims[a]);
  }
  return py::array_t<Label>(shape, strides, owner->data(), free_it);
}

template <int D>
py::tuple image_tuple(LabelImage<D>&& im) {
  const Frame<D> f = im.frame;
  py::tuple fr = frame_tuple(f);
  return py::make_tuple(labels_array(std::move(im)), fr[0], fr[1], fr[2]);
}

// ---------------------------------------------------------------- meshes --

template <int D>
py::dict mesh_dict(Mesh<D>&& m) {
  const auto np = static_cast<py::ssize_t>(m.points.size()), nc = static_cast<py::ssize_t>(m.cells.size());
  auto* pts = new std::vector<Vec<D>>(std::move(m.points));
  py::capsule free_pts(pts, [](void* p) { delete static_cast<std::vector<Vec<D>>*>(p); });
  py::array_t<double> points({np, static_cast<py::ssize_t>(D)}, {static_cast<py::ssize_t>(sizeof(Vec<D>)), static_cast<py::ssize_t>(sizeof(double))},
                             pts->empty() ? nullptr : pts->front().data(), free_pts);
  py::array_t<std::int64_t> cells({nc, static_cast<py::ssize_t>(D + 1)});
  auto c = cells.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < nc; ++i)
    for (int k = 0; k <= D; ++k) c(i, k) = m.cells[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
  py::array_t<std::int32_t> labels(nc);
  if (nc) std::memcpy(labels.mutable_data(), m.labels.data(), m.labels.size() * sizeof(std::int32_t));
  py::dict d;
  d["points"] = points;
  d["cells"] = cells;
  d["labels"] = labels;
  d["dim"] = D;
  return d;
}

template <int D>
Mesh<D> mesh_from_arrays(const py::array_t<double, py::array::c_style | py::array::forcecast>& points,
                         const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& cells,
                         const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& labels) {
  if (points.ndim() != 2 || points.shape(1) != D) raise_value(fmt::format("mesh: points must be an N x {} array", D));
  if (cells.ndim() != 2 || cells.shape(1) != D + 1) raise_value(fmt::format("mesh: cells must be an M x {} array", D + 1));
  if (labels.ndim() != 1 || labels.shape(0) != cells.shape(0))
    raise_value("mesh: labels must hold one value per cell");
  Mesh<D> m;
  const auto np = points.shape(0), nc = cells.shape(0);
  m.points.resize(static_cast<std::size_t>(np));
  auto p = points.unchecked<2>();
  for (py::ssize_t i = 0; i < np; ++i)
    for (int a = 0; a < D; ++a) {
      m.points[static_cast<std::size_t>(i)][a] = p(i, a);
      if (!std::isfinite(p(i, a))) raise_value(fmt::format("mesh: point {} is not finite", i));
    }
  auto c = cells.unchecked<2>();
  auto l = labels.unchecked<1>();
  m.cells.resize(static_cast<std::size_t>(nc));
  m.labels.resize(static_cast<std::size_t>(nc));
  for (py::ssize_t i = 0; i < nc; ++i) {
    for (int k = 0; k <= D; ++k) {
      const auto v = c(i, k);
      if (v < 0 || v >= np) raise_value(fmt::format("mesh: cell {} uses point {}, outside 0..{}", i, v, np - 1));
      m.cells[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = static_cast<std::int32_t>(v);
    }
    if (l(i) < INT32_MIN || l(i) > INT32_MAX) raise_value(fmt::format("mesh: label {} of cell {} is out of range", l(i), i));
    m.labels[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(l(i));
  }
  return m;
}

// -------------------------------------------------------------- progress --

// The core's progress callback: takes the GIL, lets Ctrl-C through and calls
// the Python callback (if any). An exception there stops the work: it is kept
// and re-raised once the core has unwound.
struct ProgressBridge {
  py::object callback;
  std::unique_ptr<py::error_already_set> error;

  void operator()(const std::string& stage, double fraction) {
    py::gil_scoped_acquire gil;
    if (error) throw Failure("interrupted");
    if (PyErr_CheckSignals() != 0) {
      error = std::make_unique<py::error_already_set>();
      throw Failure("interrupted");
    }
    if (callback.is_none()) return;
    try {
      callback(stage, fraction);
    } catch (py::error_already_set& e) {
      error = std::make_unique<py::error_already_set>(std::move(e));
      throw Failure("interrupted by the progress callback");
    }
  }
  std::function<void(const std::string&, double)> function() {
    return [this](const std::string& s, double f) { (*this)(s, f); };
  }
  // Re-raises the callback's exception (call with the GIL held).
  void rethrow() {
    if (error) {
      py::error_already_set e = std::move(*error);
      error.reset();
      throw e;
    }
  }
};

std::optional<std::vector<LabelSpan>> parse_keep(const std::optional<std::string>& spec) {
  if (!spec) return std::nullopt;
  return value_or_raise(parse_label_list(*spec));
}

// ------------------------------------------------------------------ mesh --

struct MeshArgs {
  double angle = 15, h_im = 1, h_mi = 1;
  bool mm = false, decimate = true;
  std::optional<double> max_edge;
  std::optional<std::string> labels_kept;
  int background = 0;
  bool keep_background = false, verify = true, force_3d = false;
};

template <int D>
py::dict run_mesh(const LabelImage<D>& image, const MeshArgs& a, const std::optional<std::vector<LabelSpan>>& keep,
                  ProgressBridge& bridge) {
  MeshOptions o;
  o.angle = a.angle;
  o.h_im = a.h_im;
  o.h_mi = a.h_mi;
  o.mm = a.mm;
  o.decimate = a.decimate;
  o.background = static_cast<Label>(a.background);
  o.keep_background = a.keep_background;
  o.verify = a.verify;
  o.max_edge = a.max_edge;
  o.progress = bridge.function();
  std::optional<Result<MeshResultOf<D>>> r;
  std::string selection_error;
  {
    py::gil_scoped_release release;
    const LabelImage<D>* im = &image;
    std::optional<LabelImage<D>> selected;
    if (keep) {
      auto s = select_labels(image, *keep, o.background);
      if (s) selected = std::move(*s);
      else selection_error = s.error();
    }
    if (selected) im = &*selected;
    if (selection_error.empty()) r = make_mesh(*im, o);
  }
  if (!selection_error.empty()) raise_value("labels: " + selection_error);
  bridge.rethrow();
  if (!r->ok()) raise_value(r->error());
  auto& res = r->value();
  auto j = to_json(res, o);
  if (keep) j["options"]["labels"] = label_list_text(*keep);
  py::dict d = mesh_dict(std::move(res.mesh));
  d["report"] = j.dump();
  return d;
}

py::dict mesh(const py::array& labels, const std::vector<double>& spacing, const std::vector<double>& origin,
              const std::vector<double>& direction, const MeshArgs& a, int threads, const py::object& progress) {
  if (a.background < 0 || a.background > kMaxLabel) raise_value("background: must lie in 0..65535");
  std::optional<tbb::global_control> limit;
  if (threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  const auto keep = parse_keep(a.labels_kept);
  ProgressBridge bridge{progress, nullptr};
  if (labels.ndim() == 2) return run_mesh(image_from_array<2>(labels, make_frame<2>(spacing, origin, direction)), a, keep, bridge);
  const Image3 im = image_from_array<3>(labels, make_frame<3>(spacing, origin, direction));
  if (!a.force_3d) {
    auto one = as_one_slice(im, "meshing");
    if (one.image) {
      py::dict d = run_mesh(*one.image, a, keep, bridge);
      d["note"] = one.note;
      return d;
    }
    if (!one.note.empty()) {
      py::dict d = run_mesh(im, a, keep, bridge);
      d["note"] = one.note;
      return d;
    }
  }
  return run_mesh(im, a, keep, bridge);
}

// ----------------------------------------------------------------- check --

struct CheckArgs {
  std::optional<double> angle, h_im, h_mi, max_edge;
  bool mm = false, native = true;
  double tolerance = 0.01;
  int background = 0;
  std::optional<std::string> labels_kept;
  bool fidelity = true, topology = true, force_3d = false;
};

template <int D>
std::string run_check(const LabelImage<D>& image, const Mesh<D>& mesh, const CheckArgs& a,
                      const std::optional<std::vector<LabelSpan>>& keep, ProgressBridge& bridge) {
  CheckOptions o;
  o.angle = a.angle;
  o.h_im = a.h_im;
  o.h_mi = a.h_mi;
  o.mm = a.mm;
  o.native = a.native;
  o.tolerance = a.tolerance;
  o.background = a.background;
  o.fidelity = a.fidelity;
  o.topology = a.topology;
  o.max_edge = a.max_edge;
  o.progress = bridge.function();
  std::optional<Result<CheckReport>> rep;
  std::string selection_error;
  {
    py::gil_scoped_release release;
    const LabelImage<D>* im = &image;
    const Mesh<D>* me = &mesh;
    std::optional<LabelImage<D>> selected;
    std::optional<Mesh<D>> selected_mesh;
    if (keep) {
      auto s = select_labels(image, *keep, static_cast<Label>(a.background));
      if (s) {
        selected = std::move(*s);
        selected_mesh = select_cells(mesh, *keep);
        im = &*selected;
        me = &*selected_mesh;
      } else {
        selection_error = s.error();
      }
    }
    if (selection_error.empty()) rep = catch_failure("check", [&] { return check_mesh(*im, *me, o); });
  }
  if (!selection_error.empty()) raise_value("labels: " + selection_error);
  bridge.rethrow();
  if (!rep->ok()) raise_value(rep->error());
  return to_json(rep->value()).dump();
}

py::dict check(const py::array& labels, const std::vector<double>& spacing, const std::vector<double>& origin,
               const std::vector<double>& direction,
               const py::array_t<double, py::array::c_style | py::array::forcecast>& points,
               const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& cells,
               const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& cell_labels,
               const CheckArgs& a, const py::object& progress) {
  if (a.background < 0 || a.background > kMaxLabel) raise_value("background: must lie in 0..65535");
  if (!(a.tolerance >= 1e-6 && a.tolerance <= 1.0)) raise_value("tolerance: must lie in 1e-6..1 voxel");
  if (points.ndim() != 2 || (points.shape(1) != 2 && points.shape(1) != 3))
    raise_value("mesh: points must be an N x 2 or N x 3 array");
  const int dm = static_cast<int>(points.shape(1));
  const auto keep = parse_keep(a.labels_kept);
  ProgressBridge bridge{progress, nullptr};
  py::dict d;
  if (labels.ndim() == 3) {
    Image3 im = image_from_array<3>(labels, make_frame<3>(spacing, origin, direction));
    if (dm == 3) {
      d["report"] = run_check(im, mesh_from_arrays<3>(points, cells, cell_labels), a, keep, bridge);
      return d;
    }
    auto one = a.force_3d ? OneSlice{} : as_one_slice(im, "checking");
    if (!one.image) raise_value("mesh: a 2D mesh cannot be checked against a 3D image");
    d["report"] = run_check(*one.image, mesh_from_arrays<2>(points, cells, cell_labels), a, keep, bridge);
    d["note"] = one.note;
    return d;
  }
  if (dm == 3) raise_value("mesh: a 3D mesh cannot be checked against a 2D image");
  const Image2 im = image_from_array<2>(labels, make_frame<2>(spacing, origin, direction));
  d["report"] = run_check(im, mesh_from_arrays<2>(points, cells, cell_labels), a, keep, bridge);
  return d;
}

// ------------------------------------------------------------------ files --

py::tuple read_image(const std::string& path, const std::string& nifti_frame) {
  ImageReadOptions ro;
  if (nifti_frame == "qform" || nifti_frame == "sform") ro.nifti_frame = value_or_raise(parse_nifti_frame(nifti_frame));
  else if (nifti_frame != "itk") raise_value("nifti_frame: expected 'qform', 'sform' or None");
  ImageReadInfo info;
  std::optional<Result<AnyImage>> r;
  {
    py::gil_scoped_release release;
    r = read_label_image(path, ro, &info);
  }
  if (!r->ok()) raise_value(r->error());
  py::tuple image = std::visit([](auto& im) { return image_tuple(std::move(im)); }, r->value());
  return py::make_tuple(image, info.warning, info.frame_source);
}

void write_image(const py::array& labels, const std::vector<double>& spacing, const std::vector<double>& origin,
                 const std::vector<double>& direction, const std::string& path) {
  Result<void> w;
  if (labels.ndim() == 2) {
    const auto im = image_from_array<2>(labels, make_frame<2>(spacing, origin, direction));
    py::gil_scoped_release release;
    w = write_label_image(im, path);
  } else {
    const auto im = image_from_array<3>(labels, make_frame<3>(spacing, origin, direction));
    py::gil_scoped_release release;
    w = write_label_image(im, path);
  }
  if (!w) raise_value(w.error());
}

py::array phantom(const std::string& name, int size) {
  auto r = make_phantom(name, size);
  if (!r) raise_value(r.error());
  return std::visit([](auto& im) { return labels_array(std::move(im)); }, r.value());
}

py::list phantoms() {
  py::list l;
  for (const auto& p : phantom_catalogue())
    l.append(py::dict(py::arg("name") = p.name, py::arg("dim") = p.dim, py::arg("default_size") = p.default_size,
                      py::arg("description") = p.description));
  return l;
}

void write_mesh_file(const py::array_t<double, py::array::c_style | py::array::forcecast>& points,
                     const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& cells,
                     const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& labels,
                     const std::string& path, int msh_version, bool msh_binary, int outside_label) {
  MeshWriteOptions wo;
  wo.msh_version = msh_version;
  wo.msh_binary = msh_binary;
  wo.outside_label = outside_label;
  if (msh_version != 41 && msh_version != 22) raise_value("msh_version: 41 or 22");
  if (points.ndim() != 2 || (points.shape(1) != 2 && points.shape(1) != 3))
    raise_value("mesh: points must be an N x 2 or N x 3 array");
  Result<void> w;
  if (points.shape(1) == 3) {
    const auto m = mesh_from_arrays<3>(points, cells, labels);
    py::gil_scoped_release release;
    w = write_mesh(m, path, wo);
  } else {
    const auto m = mesh_from_arrays<2>(points, cells, labels);
    py::gil_scoped_release release;
    w = write_mesh(m, path, wo);
  }
  if (!w) raise_value(w.error());
}

py::dict read_mesh_file(const std::string& path, const std::string& label_array) {
  MeshReadOptions ro;
  ro.label_array = label_array;
  std::optional<Result<AnyMesh>> r;
  {
    py::gil_scoped_release release;
    r = read_mesh(path, ro);
  }
  if (!r->ok()) raise_value(r->error());
  return std::visit([](auto& m) { return mesh_dict(std::move(m)); }, r->value());
}

}  // namespace

PYBIND11_MODULE(_hord, m) {
  m.doc() = "The C++ core of hord (use the package hord, not this module).";
  py::class_<MeshArgs>(m, "MeshArgs")
      .def(py::init<>())
      .def_readwrite("angle", &MeshArgs::angle)
      .def_readwrite("h_im", &MeshArgs::h_im)
      .def_readwrite("h_mi", &MeshArgs::h_mi)
      .def_readwrite("mm", &MeshArgs::mm)
      .def_readwrite("decimate", &MeshArgs::decimate)
      .def_readwrite("max_edge", &MeshArgs::max_edge)
      .def_readwrite("labels_kept", &MeshArgs::labels_kept)
      .def_readwrite("background", &MeshArgs::background)
      .def_readwrite("keep_background", &MeshArgs::keep_background)
      .def_readwrite("verify", &MeshArgs::verify)
      .def_readwrite("force_3d", &MeshArgs::force_3d);
  py::class_<CheckArgs>(m, "CheckArgs")
      .def(py::init<>())
      .def_readwrite("angle", &CheckArgs::angle)
      .def_readwrite("h_im", &CheckArgs::h_im)
      .def_readwrite("h_mi", &CheckArgs::h_mi)
      .def_readwrite("max_edge", &CheckArgs::max_edge)
      .def_readwrite("mm", &CheckArgs::mm)
      .def_readwrite("native", &CheckArgs::native)
      .def_readwrite("tolerance", &CheckArgs::tolerance)
      .def_readwrite("background", &CheckArgs::background)
      .def_readwrite("labels_kept", &CheckArgs::labels_kept)
      .def_readwrite("fidelity", &CheckArgs::fidelity)
      .def_readwrite("topology", &CheckArgs::topology)
      .def_readwrite("force_3d", &CheckArgs::force_3d);
  m.def("mesh", &mesh, py::arg("labels"), py::arg("spacing"), py::arg("origin"), py::arg("direction"), py::arg("args"),
        py::arg("threads"), py::arg("progress"));
  m.def("check", &check, py::arg("labels"), py::arg("spacing"), py::arg("origin"), py::arg("direction"),
        py::arg("points"), py::arg("cells"), py::arg("cell_labels"), py::arg("args"), py::arg("progress"));
  m.def("read_image", &read_image, py::arg("path"), py::arg("nifti_frame"));
  m.def("write_image", &write_image, py::arg("labels"), py::arg("spacing"), py::arg("origin"), py::arg("direction"),
        py::arg("path"));
  m.def("phantom", &phantom, py::arg("name"), py::arg("size"));
  m.def("phantoms", &phantoms);
  m.def("write_mesh", &write_mesh_file, py::arg("points"), py::arg("cells"), py::arg("labels"), py::arg("path"),
        py::arg("msh_version"), py::arg("msh_binary"), py::arg("outside_label"));
  m.def("read_mesh", &read_mesh_file, py::arg("path"), py::arg("label_array"));
}
