// cgal_mesh3: CGAL Mesh_3 on a labelled image, as the reference for the
// benchmark (bench/run_benchmark.sh, docs/benchmark-results.md).
//
//   cgal_mesh3 IMAGE OUT.mesh --facet-distance D --facet-size S --cell-size C
//              [--facet-angle 30] [--cell-radius-edge-ratio 3] [--threads N (1)]
//
// IMAGE is read by CGAL::Image_3 (.inr, .inr.gz; convert NIfTI first with
// bench/to_inr). D, S and C are in voxels of the smallest spacing and are
// multiplied by it before they reach Mesh_criteria_3. The mesher is CGAL's
// documented pipeline: Labeled_mesh_domain_3::create_labeled_image_mesh_domain
// (label 0 is outside), make_mesh_3 with perturb() and exude(), no lloyd() and
// no odt().
//
// Threads. --threads 1 (the default) runs the sequential mesher: the
// triangulation and complex are instantiated with CGAL::Sequential_tag.
// --threads N >= 2 runs CGAL's parallel Mesh_3 (refinement, perturb and exude
// on TBB, with CGAL's lock grid over the domain's bounding box): the same
// types instantiated with CGAL::Parallel_tag, the binary built with
// CGAL::TBB_support (CGAL_LINKED_WITH_TBB), and the number of TBB worker
// threads capped at N with tbb::global_control. Both are in this one binary
// (CGAL picks the sequential or the parallel code from the tag); the
// make_mesh_3 time of --threads 1 matched that of the TBB-free build on aal
// (whole and subsampled by 2) within the run-to-run noise. Neither mesher is
// deterministic from run to run (the parallel one also depends on the thread
// schedule), so repeated meshes differ slightly.
//
// Coordinates. CGAL's labelled image function evaluates the point p at the
// continuous index (p - T) / v, where T = (TX, TY, TZ) is the INR origin and
// v the spacing, and integer indices hit the voxel samples themselves
// (Image_3::labellized_trilinear_interpolation, Image_to_labeled_function_wrapper).
// So voxel i is centred at T + v∘i: exactly ITK's (and hord's) convention
// with origin = T, no half-voxel offset. The points are written unchanged
// (hord's INR reader also takes TX/TY/TZ as the origin); the only difference
// is that Image_3 keeps T as float, so the output is in the float-rounded
// frame. Note that CGAL's domain ends at the centres of the first and last
// voxel layers (points beyond them are outside), half a voxel inside hord's
// image box: labels touching the image border are clipped there.
//
// Output: Medit .mesh with the vertices of the cells in the complex and the
// Tetrahedra with their subdomain index (= image label) as reference (no
// Triangles section). Prints one line of JSON on stdout: make_mesh_3 wall
// time in seconds ("seconds") and the CPU time (user + system, all threads) of
// the process during it ("cpu_seconds"), the threads, tetrahedra and vertices
// in the complex, peak RSS in kB.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Image_3.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/make_mesh_3.h>
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <unordered_map>
#include <vector>

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh_domain = CGAL::Labeled_mesh_domain_3<K>;

[[noreturn]] void usage(const std::string& msg) {
  if (!msg.empty()) std::cerr << "cgal_mesh3: " << msg << "\n";
  std::cerr << "usage: cgal_mesh3 IMAGE OUT.mesh --facet-distance D --facet-size S --cell-size C\n"
               "                  [--facet-angle DEG (30)] [--cell-radius-edge-ratio R (3)] [--threads N (1)]\n"
               "D, S, C in voxels of the smallest spacing; IMAGE read by CGAL::Image_3 (.inr, .inr.gz);\n"
               "N = 1: sequential make_mesh_3, N >= 2: CGAL's parallel Mesh_3 on at most N TBB threads\n";
  std::exit(2);
}

double parse_number(const std::string& opt, const char* s) {
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s || *end != '\0' || !(v > 0)) usage(opt + ": expected a positive number, got '" + s + "'");
  return v;
}

std::string json_escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    if (c == '"' || c == '\\') r += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      r += buf;
      continue;
    }
    r += c;
  }
  return r;
}

int parse_threads(const std::string& opt, const char* s) {
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (end == s || *end != '\0' || v < 1 || v > 1024) usage(opt + ": expected a whole number of threads >= 1, got '" + s + "'");
  return static_cast<int>(v);
}

long peak_rss_kb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;  // kB on Linux
}

// User + system CPU seconds of the whole process (all threads) so far.
double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return s(ru.ru_utime) + s(ru.ru_stime);
}

struct Settings {
  std::string image_path, out_path;
  double facet_distance = 0, facet_size = 0, cell_size = 0;  // in voxels of the smallest spacing
  double facet_angle = 30, radius_edge = 3;
  int threads = 1;
};

// Meshes `image` with make_mesh_3 on the triangulation of concurrency tag
// Tag, writes the Medit file and prints the JSON line. Returns the exit code.
template <class Tag>
int mesh_image(const CGAL::Image_3& image, const Settings& s) {
  using Tr = typename CGAL::Mesh_triangulation_3<Mesh_domain, CGAL::Default, Tag>::type;
  using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
  using Mesh_criteria = CGAL::Mesh_criteria_3<Tr>;
  using Vertex_handle = typename Tr::Vertex_handle;

  const double h = std::min({image.vx(), image.vy(), image.vz()});
  Mesh_domain domain = Mesh_domain::create_labeled_image_mesh_domain(image);
  namespace p = CGAL::parameters;
  Mesh_criteria criteria(p::facet_angle = s.facet_angle, p::facet_size = s.facet_size * h,
                         p::facet_distance = s.facet_distance * h, p::cell_radius_edge_ratio = s.radius_edge,
                         p::cell_size = s.cell_size * h);

  const double cpu0 = cpu_seconds();
  const auto t0 = std::chrono::steady_clock::now();
  C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, p::perturb(), p::exude(), p::no_lloyd(), p::no_odt());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = cpu_seconds() - cpu0;

  // Medit output: only the vertices of cells in the complex, renumbered from 1.
  const Tr& tr = c3t3.triangulation();
  std::unordered_map<Vertex_handle, std::size_t> index;
  std::vector<Vertex_handle> order;
  std::map<int, std::size_t> per_label;
  for (auto c = c3t3.cells_in_complex_begin(); c != c3t3.cells_in_complex_end(); ++c) {
    ++per_label[static_cast<int>(c3t3.subdomain_index(c))];
    for (int k = 0; k < 4; ++k)
      if (index.emplace(c->vertex(k), order.size() + 1).second) order.push_back(c->vertex(k));
  }
  {
    std::ofstream os(s.out_path);
    if (!os) {
      std::cerr << s.out_path << ": cannot open for writing\n";
      return 2;
    }
    os.precision(17);
    os << "MeshVersionFormatted 1\nDimension 3\nVertices\n" << order.size() << "\n";
    for (const auto& v : order) {
      const auto& pt = tr.point(v);
      os << CGAL::to_double(pt.x()) << ' ' << CGAL::to_double(pt.y()) << ' ' << CGAL::to_double(pt.z()) << " 0\n";
    }
    os << "Tetrahedra\n" << c3t3.number_of_cells_in_complex() << "\n";
    for (auto c = c3t3.cells_in_complex_begin(); c != c3t3.cells_in_complex_end(); ++c) {
      for (int k = 0; k < 4; ++k) os << index[c->vertex(k)] << ' ';
      os << c3t3.subdomain_index(c) << "\n";
    }
    os << "End\n";
    if (!os.flush()) {
      std::cerr << s.out_path << ": write failed\n";
      return 2;
    }
  }

  std::cout << "{\"tool\": \"cgal_mesh3\", \"cgal_version\": \"" << CGAL_VERSION_STR << "\", \"image\": \""
            << json_escape(s.image_path) << "\", \"output\": \"" << json_escape(s.out_path)
            << "\", \"dims\": [" << image.xdim() << ", " << image.ydim() << ", " << image.zdim()
            << "], \"min_spacing\": " << h << ", \"facet_distance_voxels\": " << s.facet_distance
            << ", \"facet_size_voxels\": " << s.facet_size << ", \"cell_size_voxels\": " << s.cell_size
            << ", \"facet_angle\": " << s.facet_angle << ", \"cell_radius_edge_ratio\": " << s.radius_edge
            << ", \"threads\": " << s.threads << ", \"concurrency\": \""
            << (std::is_same_v<Tag, CGAL::Parallel_tag> ? "parallel" : "sequential") << "\", \"seconds\": " << seconds
            << ", \"cpu_seconds\": " << cpu << ", \"tetrahedra\": " << c3t3.number_of_cells_in_complex()
            << ", \"vertices\": " << order.size() << ", \"tetrahedra_per_label\": {";
  bool first = true;
  for (const auto& [l, n] : per_label) {
    std::cout << (first ? "" : ", ") << "\"" << l << "\": " << n;
    first = false;
  }
  std::cout << "}, \"peak_rss_kb\": " << peak_rss_kb() << "}" << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char* argv[]) {
  Settings s;
  std::optional<double> facet_distance, facet_size, cell_size;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") usage("");
    else if (a == "--facet-distance") facet_distance = parse_number(a, value());
    else if (a == "--facet-size") facet_size = parse_number(a, value());
    else if (a == "--cell-size") cell_size = parse_number(a, value());
    else if (a == "--facet-angle") s.facet_angle = parse_number(a, value());
    else if (a == "--cell-radius-edge-ratio") s.radius_edge = parse_number(a, value());
    else if (a == "--threads") s.threads = parse_threads(a, value());
    else if (!a.empty() && a[0] == '-') usage("unknown option " + a);
    else if (s.image_path.empty()) s.image_path = a;
    else if (s.out_path.empty()) s.out_path = a;
    else usage("unexpected argument " + a);
  }
  if (s.image_path.empty() || s.out_path.empty()) usage("IMAGE and OUT.mesh are required");
  if (!facet_distance || !facet_size || !cell_size) usage("--facet-distance, --facet-size and --cell-size are required");
  s.facet_distance = *facet_distance;
  s.facet_size = *facet_size;
  s.cell_size = *cell_size;

  CGAL::Image_3 image;
  if (!image.read(s.image_path.c_str())) {
    std::cerr << s.image_path << ": CGAL::Image_3 cannot read it\n";
    return 2;
  }
  if (!(std::min({image.vx(), image.vy(), image.vz()}) > 0)) {
    std::cerr << s.image_path << ": non-positive spacing\n";
    return 2;
  }

  // At most s.threads TBB threads in this process (the parallel mesher's
  // tasks run on TBB's arena; the sequential one uses none).
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(s.threads));
  if (s.threads == 1) return mesh_image<CGAL::Sequential_tag>(image, s);
  return mesh_image<CGAL::Parallel_tag>(image, s);
}
