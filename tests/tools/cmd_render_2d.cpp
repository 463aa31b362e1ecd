// `hord_testtool render-2d OUT.ppm MESH...`: draws 2D meshes side by side
// (triangles coloured by material, edges dark) into a binary PPM, for the
// figures in docs/ (bench/figure_2d.sh converts it to PNG with VTK).
#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "hord/mesh_io.hpp"
#include "testtool.hpp"

namespace hord::testtool {
namespace {

struct Args {
  std::string output;
  std::vector<std::string> meshes;
  int scale = 6;  // pixels per world unit
};

using RGB = std::array<unsigned char, 3>;

RGB colour(std::int32_t label) {
  static const RGB palette[] = {{255, 255, 255}, {120, 210, 230}, {250, 215, 60}, {160, 200, 120}, {230, 150, 150},
                                {180, 160, 220}, {240, 180, 110}, {150, 190, 200}, {210, 210, 150}, {200, 150, 190}};
  return palette[static_cast<std::size_t>(label) % std::size(palette)];
}

struct Canvas {
  int w, h;
  std::vector<RGB> px;
  void set(int x, int y, RGB c) {
    if (x >= 0 && y >= 0 && x < w && y < h) px[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)] = c;
  }
};

void draw(Canvas& cv, const Mesh<2>& m, double x0, double y0, double lo_x, double hi_y, int scale) {
  auto to_px = [&](const Vec<2>& p) { return std::array<double, 2>{x0 + (p[0] - lo_x) * scale, y0 + (hi_y - p[1]) * scale}; };
  for (std::size_t c = 0; c < m.cells.size(); ++c) {
    std::array<std::array<double, 2>, 3> v;
    for (int k = 0; k < 3; ++k) v[static_cast<std::size_t>(k)] = to_px(m.points[static_cast<std::size_t>(m.cells[c][static_cast<std::size_t>(k)])]);
    const int xa = static_cast<int>(std::floor(std::min({v[0][0], v[1][0], v[2][0]})));
    const int xb = static_cast<int>(std::ceil(std::max({v[0][0], v[1][0], v[2][0]})));
    const int ya = static_cast<int>(std::floor(std::min({v[0][1], v[1][1], v[2][1]})));
    const int yb = static_cast<int>(std::ceil(std::max({v[0][1], v[1][1], v[2][1]})));
    auto edge = [](const std::array<double, 2>& a, const std::array<double, 2>& b, double x, double y) {
      return (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]);
    };
    for (int y = ya; y <= yb; ++y)
      for (int x = xa; x <= xb; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double e0 = edge(v[0], v[1], px, py), e1 = edge(v[1], v[2], px, py), e2 = edge(v[2], v[0], px, py);
        if ((e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0)) cv.set(x, y, colour(m.labels[c]));
      }
  }
  for (const auto& c : m.cells)
    for (int k = 0; k < 3; ++k) {
      const auto a = to_px(m.points[static_cast<std::size_t>(c[static_cast<std::size_t>(k)])]);
      const auto b = to_px(m.points[static_cast<std::size_t>(c[static_cast<std::size_t>((k + 1) % 3)])]);
      const int n = static_cast<int>(std::ceil(std::max(std::abs(b[0] - a[0]), std::abs(b[1] - a[1])))) + 1;
      for (int i = 0; i <= n; ++i) {
        const double t = static_cast<double>(i) / n;
        cv.set(static_cast<int>(a[0] + t * (b[0] - a[0])), static_cast<int>(a[1] + t * (b[1] - a[1])), {40, 40, 40});
      }
    }
}

Register reg([](CLI::App& app) {
  auto args = std::make_shared<Args>();
  auto* c = app.add_subcommand("render-2d", "Draw 2D meshes side by side into a PPM image");
  c->add_option("OUT", args->output, "output .ppm")->required();
  c->add_option("MESH", args->meshes, "2D meshes")->required();
  c->add_option("--scale", args->scale, "pixels per world unit");
  c->callback([args] {
    std::vector<Mesh<2>> ms;
    double lo_x = 1e300, hi_x = -1e300, lo_y = 1e300, hi_y = -1e300;
    for (const auto& f : args->meshes) {
      auto r = read_mesh(f);
      if (!r) throw std::runtime_error(r.error());
      if (!std::holds_alternative<Mesh<2>>(*r)) throw std::runtime_error(f + ": not a 2D mesh");
      ms.push_back(std::get<Mesh<2>>(*r));
      for (const auto& p : ms.back().points)
        lo_x = std::min(lo_x, p[0]), hi_x = std::max(hi_x, p[0]), lo_y = std::min(lo_y, p[1]), hi_y = std::max(hi_y, p[1]);
    }
    const int margin = 10;
    const int pw = static_cast<int>(std::ceil((hi_x - lo_x) * args->scale)) + 2 * margin;
    const int ph = static_cast<int>(std::ceil((hi_y - lo_y) * args->scale)) + 2 * margin;
    Canvas cv{pw * static_cast<int>(ms.size()), ph, {}};
    cv.px.assign(static_cast<std::size_t>(cv.w) * static_cast<std::size_t>(cv.h), {255, 255, 255});
    for (std::size_t i = 0; i < ms.size(); ++i) draw(cv, ms[i], static_cast<double>(i) * pw + margin, margin, lo_x, hi_y, args->scale);
    std::ofstream out(args->output, std::ios::binary);
    out << "P6\n" << cv.w << " " << cv.h << "\n255\n";
    for (const auto& p : cv.px) out.write(reinterpret_cast<const char*>(p.data()), 3);
    if (!out) throw std::runtime_error(args->output + ": cannot write");
  });
});

}  // namespace
}  // namespace hord::testtool
