// Abaqus input (.inp) writer: *NODE, then one *ELEMENT block per label
// (ELSET=MAT<label>, MATm<|label|> for negative labels since '-' is not allowed
// in Abaqus names). Node id = point index + 1, element id = cell index + 1.
#include "io/mesh_io_impl.hpp"
#include "io/text_scan.hpp"

namespace hord::io {

template <int D>
void write_abaqus(const Mesh<D>& mesh, const std::string& path) {
  const LabelBlocks blocks = group_by_label(mesh.labels);
  OutFile f(path);
  BufferedOut w(f);
  fmt::format_to(w.out(), "*HEADING\nhord mesh: {} nodes, {} {}\n*NODE\n", mesh.points.size(), mesh.cells.size(),
                 D == 3 ? "tetrahedra" : "triangles");
  for (std::size_t p = 0; p < mesh.points.size(); ++p) {
    const auto& x = mesh.points[p];
    if constexpr (D == 3) fmt::format_to(w.out(), FMT_COMPILE("{}, {}, {}, {}\n"), p + 1, x[0], x[1], x[2]);
    else fmt::format_to(w.out(), FMT_COMPILE("{}, {}, {}\n"), p + 1, x[0], x[1]);
    w.maybe_flush();
  }
  for (std::size_t k = 0; k < blocks.labels.size(); ++k) {
    const std::int32_t l = blocks.labels[k];
    fmt::format_to(w.out(), "*ELEMENT, TYPE={}, ELSET=MAT{}{}\n", D == 3 ? "C3D4" : "CPS3", l < 0 ? "m" : "",
                   l < 0 ? -static_cast<std::int64_t>(l) : static_cast<std::int64_t>(l));
    for (std::size_t i = blocks.begin[k]; i < blocks.begin[k + 1]; ++i) {
      const auto c = static_cast<std::size_t>(blocks.order[i]);
      const auto& v = mesh.cells[c];
      if constexpr (D == 3)
        fmt::format_to(w.out(), FMT_COMPILE("{}, {}, {}, {}, {}\n"), c + 1, v[0] + 1, v[1] + 1, v[2] + 1, v[3] + 1);
      else
        fmt::format_to(w.out(), FMT_COMPILE("{}, {}, {}, {}\n"), c + 1, v[0] + 1, v[1] + 1, v[2] + 1);
      w.maybe_flush();
    }
  }
  w.flush();
  f.close();
}

template void write_abaqus<2>(const Mesh<2>&, const std::string&);
template void write_abaqus<3>(const Mesh<3>&, const std::string&);

}  // namespace hord::io
