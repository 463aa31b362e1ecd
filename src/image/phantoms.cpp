// Synthetic label images. Shapes are defined in the unit cube [0,1]^D (voxel
// centres at (i + 0.5) / n) so that every size gives the same object.
#include <cmath>
#include <functional>
#include <random>

#include "hord/phantom.hpp"

namespace hord {

namespace {

using P3 = std::array<double, 3>;
using P2 = std::array<double, 2>;

double sq(double x) { return x * x; }
double dist2(const P3& a, const P3& b) { return sq(a[0] - b[0]) + sq(a[1] - b[1]) + sq(a[2] - b[2]); }

Image3 sample3(int n, const std::function<Label(const P3&)>& f) {
  Image3 im;
  im.dims = {n, n, n};
  im.labels.resize(static_cast<std::size_t>(n) * n * n);
  std::size_t k = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) im.labels[k++] = f({(x + 0.5) / n, (y + 0.5) / n, (z + 0.5) / n});
  return im;
}

Image2 sample2(int n, const std::function<Label(const P2&)>& f) {
  Image2 im;
  im.dims = {n, n};
  im.labels.resize(static_cast<std::size_t>(n) * n);
  std::size_t k = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) im.labels[k++] = f({(x + 0.5) / n, (y + 0.5) / n});
  return im;
}

const P3 kC{0.5, 0.5, 0.5};

// Solid torus around axis `axis` (0 x, 1 y, 2 z) centred at c.
bool in_torus(const P3& p, const P3& c, int axis, double R, double r) {
  const double u = p[(axis + 1) % 3] - c[(axis + 1) % 3];
  const double v = p[(axis + 2) % 3] - c[(axis + 2) % 3];
  const double w = p[axis] - c[axis];
  return sq(std::sqrt(u * u + v * v) - R) + w * w <= r * r;
}

Image3 voronoi_ball(int n) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<P3> seeds;
  while (seeds.size() < 12) {
    P3 s{u(rng), u(rng), u(rng)};
    if (s[0] * s[0] + s[1] * s[1] + s[2] * s[2] > 1.0) continue;
    seeds.push_back({0.5 + 0.38 * s[0], 0.5 + 0.38 * s[1], 0.5 + 0.38 * s[2]});
  }
  return sample3(n, [&](const P3& p) -> Label {
    if (dist2(p, kC) > sq(0.42)) return 0;
    std::size_t best = 0;
    for (std::size_t i = 1; i < seeds.size(); ++i)
      if (dist2(p, seeds[i]) < dist2(p, seeds[best])) best = i;
    return static_cast<Label>(best + 1);
  });
}

// Voxel-exact configurations whose boundary is not a manifold: cubes touching
// along an edge or at a corner, a one-voxel speck, a checkerboard of two labels.
Image3 pinches(int n) {
  Image3 im;
  im.dims = {n, n, n};
  im.labels.assign(static_cast<std::size_t>(n) * n * n, 0);
  auto set = [&](int x, int y, int z, Label l) {
    if (x >= 0 && y >= 0 && z >= 0 && x < n && y < n && z < n) im.labels[static_cast<std::size_t>(x + n * (y + n * z))] = l;
  };
  auto box = [&](int x0, int y0, int z0, int s, Label l) {
    for (int z = z0; z < z0 + s; ++z)
      for (int y = y0; y < y0 + s; ++y)
        for (int x = x0; x < x0 + s; ++x) set(x, y, z, l);
  };
  const int s = std::max(2, n / 8);
  const int a = n / 8, b = n / 2;
  box(a, a, a, s, 1);          // two cubes of label 1 sharing an edge
  box(a + s, a + s, a, s, 1);
  box(b, a, a, s, 2);          // label 2 and 3 touching at a corner
  box(b + s, a + s, a + s, s, 3);
  set(a, b, a, 4);             // single-voxel specks
  set(a + 2, b, a, 4);
  set(a + 1, b + 1, a + 1, 5);
  for (int z = b; z < b + s; ++z)  // a small 3D checkerboard of labels 1 and 2
    for (int y = b; y < b + s; ++y)
      for (int x = b; x < b + s; ++x) set(x, y, z, static_cast<Label>(1 + ((x + y + z) & 1)));
  box(a, b + s, b, s, 6);      // a cube of 6 with an edge-touching cube of 1
  box(a + s, b + 2 * s, b, s, 1);
  return im;
}

Image2 brain_slice(int n) {
  // A simplified brain (label 1) with a folded outline, two ventricles
  // (background holes) and a tumour (label 2), as in the paper's Fig. 2.
  return sample2(n, [](const P2& p) -> Label {
    const double x = p[0] - 0.5, y = p[1] - 0.5;
    const double t = std::atan2(y, x);
    const double r = std::sqrt(sq(x / 0.80) + sq(y / 0.95)) * 2.0;
    const double outline = 0.82 + 0.035 * std::sin(9 * t) + 0.02 * std::sin(23 * t + 1.0);
    if (r > outline) return 0;
    if (sq((x - 0.2) / 0.11) + sq((y + 0.17) / 0.09) <= 1.0) return 2;
    const double vx = std::abs(x) - 0.07, vy = y - 0.03;
    if (sq(vx / 0.04) + sq(vy / 0.13) <= 1.0) return 0;
    return 1;
  });
}

Image2 letters(int n) {
  // Block letters with holes, one label each: O, A, B, P, D, R on a 3×2 grid.
  return sample2(n, [](const P2& p) -> Label {
    const int col = static_cast<int>(p[0] * 3), row = static_cast<int>(p[1] * 2);
    const double u = p[0] * 3 - col, v = p[1] * 2 - row;  // cell coordinates in [0,1)
    const int letter = row * 3 + col;
    const bool frame = u > 0.15 && u < 0.85 && v > 0.1 && v < 0.9;
    if (!frame) return 0;
    const double s = 0.16;  // stroke width
    const bool left = u < 0.15 + s, right = u > 0.85 - s, top = v < 0.1 + s, bottom = v > 0.9 - s;
    const bool mid = std::abs(v - 0.5) < s / 2;
    bool on = false;
    switch (letter) {
      case 0: on = left || right || top || bottom; break;                 // O
      case 1: on = left || right || top || mid; break;                    // A
      case 2: on = left || top || bottom || mid || (right && std::abs(v - 0.5) > 0.06); break;  // B
      case 3: on = left || top || mid || (right && v < 0.5); break;       // P
      case 4: on = left || top || bottom || (right && v > 0.2 && v < 0.8) ||
                   (u > 0.6 && (v < 0.1 + s + 0.1 || v > 0.9 - s - 0.1) && u < 0.85 - s + 0.1); break;  // D
      default: on = left || top || mid || (right && v < 0.5) || (u > 0.5 && v > 0.5 && std::abs((u - 0.5) - (v - 0.5)) < s); break;  // R
    }
    return on ? static_cast<Label>(letter + 1) : Label{0};
  });
}

Image2 voronoi_disk(int n) {
  std::mt19937 rng(777);
  std::uniform_real_distribution<double> u(0.1, 0.9);
  std::vector<P2> seeds;
  for (int i = 0; i < 10; ++i) seeds.push_back({u(rng), u(rng)});
  return sample2(n, [&](const P2& p) -> Label {
    if (sq(p[0] - 0.5) + sq(p[1] - 0.5) > sq(0.45)) return 0;
    std::size_t best = 0;
    for (std::size_t i = 1; i < seeds.size(); ++i)
      if (sq(p[0] - seeds[i][0]) + sq(p[1] - seeds[i][1]) < sq(p[0] - seeds[best][0]) + sq(p[1] - seeds[best][1])) best = i;
    return static_cast<Label>(best + 1);
  });
}

Image2 corners2(int n) {
  // Pixels and squares touching only at a corner, a checkerboard, specks.
  Image2 im;
  im.dims = {n, n};
  im.labels.assign(static_cast<std::size_t>(n) * n, 0);
  auto set = [&](int x, int y, Label l) {
    if (x >= 0 && y >= 0 && x < n && y < n) im.labels[static_cast<std::size_t>(x + n * y)] = l;
  };
  const int s = std::max(2, n / 8), a = n / 8, b = n / 2;
  for (int y = 0; y < s; ++y)
    for (int x = 0; x < s; ++x) {
      set(a + x, a + y, 1);
      set(a + s + x, a + s + y, 1);  // same label, corner contact
      set(b + x, a + y, 2);
      set(b + s + x, a + s + y, 3);  // different labels, corner contact
      set(a + x, b + y, static_cast<Label>(1 + ((x + y) & 1)));  // checkerboard
    }
  set(b + 1, b + 1, 4);
  set(b + 2, b + 2, 4);
  set(b + 4, b + 1, 5);
  return im;
}

struct Entry {
  PhantomInfo info;
  std::function<AnyImage(int)> make;
};

const std::vector<Entry>& entries() {
  static const std::vector<Entry> e = {
      {{"ball", 3, 48, "a ball (label 1)"},
       [](int n) -> AnyImage { return sample3(n, [](const P3& p) -> Label { return dist2(p, kC) <= sq(0.35) ? 1 : 0; }); }},
      {{"nested", 3, 48, "three nested spheres (labels 1, 2, 3)"},
       [](int n) -> AnyImage {
         return sample3(n, [](const P3& p) -> Label {
           const double d = dist2(p, kC);
           return d <= sq(0.15) ? 3 : d <= sq(0.28) ? 2 : d <= sq(0.4) ? 1 : 0;
         });
       }},
      {{"torus", 3, 48, "a solid torus (label 1, genus 1)"},
       [](int n) -> AnyImage { return sample3(n, [](const P3& p) -> Label { return in_torus(p, kC, 2, 0.28, 0.11) ? 1 : 0; }); }},
      {{"linked_tori", 3, 64, "two linked solid tori (labels 1 and 2)"},
       [](int n) -> AnyImage {
         return sample3(n, [](const P3& p) -> Label {
           if (in_torus(p, {0.39, 0.5, 0.5}, 2, 0.2, 0.07)) return 1;
           if (in_torus(p, {0.61, 0.5, 0.5}, 1, 0.2, 0.07)) return 2;
           return 0;
         });
       }},
      {{"cavity", 3, 48, "a ball (1) with a cavity holding a smaller ball (2)"},
       [](int n) -> AnyImage {
         return sample3(n, [](const P3& p) -> Label {
           const double d = dist2(p, kC);
           return d <= sq(0.14) ? 2 : d <= sq(0.26) ? 0 : d <= sq(0.42) ? 1 : 0;
         });
       }},
      {{"cassini", 3, 100, "a Cassini-oval solid with a thin waist (label 1), the paper's synthetic test"},
       [](int n) -> AnyImage {
         return sample3(n, [](const P3& p) -> Label {
           const double a = 0.28, b = 0.29;
           const double x = p[0] - 0.5, r2 = sq(p[1] - 0.5) + sq(p[2] - 0.5);
           return (sq(x - a) + r2) * (sq(x + a) + r2) <= std::pow(b, 4) ? 1 : 0;
         });
       }},
      {{"voronoi", 3, 48, "12 Voronoi cells in a ball (labels 1..12, many triple junctions)"},
       [](int n) -> AnyImage { return voronoi_ball(n); }},
      {{"plate", 3, 48, "a one-voxel-thin square plate (label 1)"},
       [](int n) -> AnyImage {
         return sample3(n, [n](const P3& p) -> Label {
           const int z = static_cast<int>(p[2] * n);
           return (z == n / 2 && std::abs(p[0] - 0.5) < 0.35 && std::abs(p[1] - 0.5) < 0.3) ? 1 : 0;
         });
       }},
      {{"pinches", 3, 32, "edge- and corner-touching cubes, specks, a checkerboard (labels 1..6)"},
       [](int n) -> AnyImage { return pinches(n); }},
      {{"disk_hole", 2, 64, "2D: a disk with a hole (label 1)"},
       [](int n) -> AnyImage {
         return sample2(n, [](const P2& p) -> Label {
           const double d = sq(p[0] - 0.5) + sq(p[1] - 0.5);
           return (d <= sq(0.4) && d > sq(0.16)) ? 1 : 0;
         });
       }},
      {{"brain", 2, 128, "2D: a brain slice (1) with a tumour (2) and ventricles, as in the paper's Fig. 2"},
       [](int n) -> AnyImage { return brain_slice(n); }},
      {{"letters", 2, 96, "2D: block letters O A B P D R with holes (labels 1..6)"},
       [](int n) -> AnyImage { return letters(n); }},
      {{"voronoi2d", 2, 64, "2D: 10 Voronoi cells in a disk (labels 1..10)"},
       [](int n) -> AnyImage { return voronoi_disk(n); }},
      {{"corners2d", 2, 32, "2D: pixels touching only at a corner, a checkerboard, specks"},
       [](int n) -> AnyImage { return corners2(n); }},
  };
  return e;
}

}  // namespace

const std::vector<PhantomInfo>& phantom_catalogue() {
  static const std::vector<PhantomInfo> list = [] {
    std::vector<PhantomInfo> l;
    for (const auto& e : entries()) l.push_back(e.info);
    return l;
  }();
  return list;
}

Result<AnyImage> make_phantom(const std::string& name, int size) {
  for (const auto& e : entries()) {
    if (e.info.name != name) continue;
    const int n = size > 0 ? size : e.info.default_size;
    const int lo = 8, hi = e.info.dim == 3 ? 1024 : 16384;
    if (n < lo || n > hi)
      return Error{"phantom " + name + ": size " + std::to_string(n) + " outside " + std::to_string(lo) + ".." +
                   std::to_string(hi)};
    return e.make(n);
  }
  std::string names;
  for (const auto& e : entries()) names += (names.empty() ? "" : ", ") + e.info.name;
  return Error{"unknown phantom '" + name + "' (known: " + names + ")"};
}

}  // namespace hord
