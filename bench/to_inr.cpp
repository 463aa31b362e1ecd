// to_inr: converts a 3D label image (any format hord reads) to CGAL's INR, so
// that CGAL::Image_3 (bench/cgal_mesh3) can read it.
//
//   to_inr INPUT OUTPUT.inr[.gz]
//
// INR has no direction matrix. When the image's direction is a signed
// permutation (the usual case: NIfTI read through ITK gets diag(-1,-1,1) from
// the RAS -> LPS flip), the voxels are re-indexed so that index axis w runs
// along +world axis w; every voxel keeps its exact world position, so meshes
// made from the INR overlay the original image in world (ITK) coordinates.
// Any other direction is refused. The origin and spacing are written exactly;
// nothing is resampled.
#include <cmath>
#include <cstdio>
#include <string>

#include "hord/image_io.hpp"

namespace {

// Re-indexes `in` so that its direction becomes the identity, when its
// direction is a signed permutation. Returns false otherwise.
bool to_identity_direction(const hord::Image3& in, hord::Image3& out) {
  const auto& f = in.frame;
  int axis_of_world[3] = {-1, -1, -1};  // index axis running along world axis w
  int sign[3] = {0, 0, 0};
  for (int a = 0; a < 3; ++a) {  // column a = world direction of index axis a
    int w_found = -1;
    for (int w = 0; w < 3; ++w) {
      const double d = f.direction[w * 3 + a];
      if (std::abs(std::abs(d) - 1.0) < 1e-6) {
        if (w_found >= 0) return false;
        w_found = w;
      } else if (std::abs(d) > 1e-6) {
        return false;
      }
    }
    if (w_found < 0 || axis_of_world[w_found] >= 0) return false;
    axis_of_world[w_found] = a;
    sign[w_found] = f.direction[w_found * 3 + a] > 0 ? 1 : -1;
  }
  out.frame = hord::Frame<3>::identity();
  for (int w = 0; w < 3; ++w) {
    const int a = axis_of_world[w];
    out.dims[w] = in.dims[a];
    out.frame.spacing[w] = f.spacing[a];
  }
  // World position of the voxel the new index 0 lands on: along world axis w,
  // world_w = origin_w + sign_w * spacing_a * i_a.
  for (int w = 0; w < 3; ++w) {
    const int a = axis_of_world[w];
    out.frame.origin[w] = f.origin[w] + (sign[w] > 0 ? 0.0 : -f.spacing[a] * static_cast<double>(in.dims[a] - 1));
  }
  out.labels.resize(in.labels.size());
  hord::IVec<3> j{};
  for (j[2] = 0; j[2] < out.dims[2]; ++j[2])
    for (j[1] = 0; j[1] < out.dims[1]; ++j[1])
      for (j[0] = 0; j[0] < out.dims[0]; ++j[0]) {
        hord::IVec<3> i{};
        for (int w = 0; w < 3; ++w) {
          const int a = axis_of_world[w];
          i[a] = sign[w] > 0 ? j[w] : in.dims[a] - 1 - j[w];
        }
        out.labels[static_cast<std::size_t>(out.linear(j))] = in.at(i);
      }
  return true;
}

}  // namespace

int main(int argc, char* argv[]) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: to_inr INPUT OUTPUT.inr[.gz]\n");
    return 2;
  }
  auto im = hord::read_label_image_3d(argv[1]);
  if (!im) {
    std::fprintf(stderr, "%s\n", im.error().c_str());
    return 2;
  }
  const hord::Image3* src = &im.value();
  hord::Image3 reoriented;
  if (!src->frame.direction_is_identity()) {
    if (!to_identity_direction(*src, reoriented)) {
      std::fprintf(stderr, "%s: direction is not a signed permutation; INR cannot represent it\n", argv[1]);
      return 2;
    }
    std::fprintf(stderr, "to_inr: %s: direction re-indexed to the identity (same world voxels)\n", argv[1]);
    src = &reoriented;
  }
  auto w = hord::write_label_image(*src, argv[2]);
  if (!w) {
    std::fprintf(stderr, "%s\n", w.error().c_str());
    return 2;
  }
  return 0;
}
