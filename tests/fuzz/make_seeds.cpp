// make_fuzz_seeds OUTDIR: writes seed inputs for every harness into
// OUTDIR/<harness>/, made from files the project itself writes (label images
// through write_label_image and ITK, meshes of tiny images through make_mesh
// and write_mesh), with each harness's leading option bytes. scripts/fuzz.sh
// --seed runs it and minimises the result into tests/fuzz/corpus/ (-merge=1).
#include <fmt/format.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include "hord/image_io.hpp"
#ifndef HORD_SEEDS_IMAGES_ONLY
#include "hord/mesh_io.hpp"
#include "hord/mesher.hpp"
#endif
#include "io/itk_write_raw.hpp"

namespace fs = std::filesystem;
using namespace hord;

namespace {

std::string g_out, g_tmp;
int g_count = 0;

std::vector<std::uint8_t> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void seed(const std::string& harness, const std::string& name, const std::vector<std::uint8_t>& bytes) {
  fs::create_directories(g_out + "/" + harness);
  std::ofstream(g_out + "/" + harness + "/" + name, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  ++g_count;
}

std::vector<std::uint8_t> prefixed(std::vector<std::uint8_t> prefix, const std::vector<std::uint8_t>& rest) {
  prefix.insert(prefix.end(), rest.begin(), rest.end());
  return prefix;
}

void must(const Result<void>& r) {
  if (!r) throw std::runtime_error(r.error());
}

Image3 tiny3(bool anisotropic) {
  Image3 im;
  im.dims = {4, 3, 3};
  if (anisotropic) {
    im.frame.spacing = {0.5, 1.0, 2.0};
    im.frame.origin = {-1.25, 2.5, 0.125};
  } else {
    im.frame.spacing = {1, 1, 1};
  }
  im.labels.assign(static_cast<std::size_t>(im.size()), 0);
  for (std::int64_t k = 0; k < 2; ++k)
    for (std::int64_t j = 0; j < 2; ++j)
      for (std::int64_t i = 1; i < 3; ++i) im.labels[static_cast<std::size_t>(im.linear({i, j, k}))] = 1;
  im.labels[static_cast<std::size_t>(im.linear({3, 2, 2}))] = 2;
  return im;
}

Image2 tiny2() {
  Image2 im;
  im.dims = {5, 4};
  im.frame.spacing = {1, 1};
  im.labels.assign(static_cast<std::size_t>(im.size()), 0);
  for (std::int64_t j = 1; j < 3; ++j)
    for (std::int64_t i = 1; i < 4; ++i) im.labels[static_cast<std::size_t>(im.linear({i, j}))] = i == 3 ? 2 : 1;
  return im;
}

#ifndef HORD_SEEDS_IMAGES_ONLY
template <int D>
Mesh<D> mesh_of(const LabelImage<D>& im) {
  MeshOptions o;
  o.angle = 15;
  o.verify = false;
  auto r = make_mesh(im, o);
  if (!r) throw std::runtime_error(r.error());
  return r->mesh;
}

#endif

// Image seeds: the ITK harness's first byte is the index of the extension.
void image_seeds() {
  const Image3 a = tiny3(false), b = tiny3(true);
  const Image2 c = tiny2();
  auto itk_seed = [](int selector, const std::string& name, const std::string& file) {
    seed("image", name, prefixed({static_cast<std::uint8_t>(selector)}, slurp(file)));
  };
  must(write_label_image(a, g_tmp + "/a.nii"));
  itk_seed(0, "a.nii", g_tmp + "/a.nii");
  must(write_label_image(c, g_tmp + "/c.nii"));
  itk_seed(0, "c2d.nii", g_tmp + "/c.nii");
  must(write_label_image(b, g_tmp + "/b.nii.gz"));
  itk_seed(1, "b.nii.gz", g_tmp + "/b.nii.gz");

  std::vector<std::uint8_t> v8(a.labels.begin(), a.labels.end());
  std::vector<std::uint16_t> v16(a.labels.begin(), a.labels.end());
  v16[5] = 300;
  std::vector<float> vf(a.labels.begin(), a.labels.end());
  io::RawImageSpec spec;
  spec.dims = {4, 3, 3};
  spec.spacing = {0.5, 1.0, 2.0};
  spec.origin = {1, 2, 3};
  struct Raw {
    int selector;
    std::string name;
    io::RawType type;
    const void* data;
    bool compress;
  };
  const Raw raws[] = {{2, "u8.nrrd", io::RawType::u8, v8.data(), false},
                      {2, "u16z.nrrd", io::RawType::u16, v16.data(), true},
                      {3, "u8.nhdr", io::RawType::u8, v8.data(), false},
                      {4, "u8.mha", io::RawType::u8, v8.data(), false},
                      {4, "f32z.mha", io::RawType::f32, vf.data(), true},
                      {5, "u16.mhd", io::RawType::u16, v16.data(), false}};
  for (const auto& r : raws) {
    spec.type = r.type;
    spec.compress = r.compress;
    const std::string file = g_tmp + "/" + r.name;
    must(io::itk_write_raw(file, spec, r.data));
    itk_seed(r.selector, r.name, file);
  }
  io::RawImageSpec s2;
  s2.dims = {5, 4};
  std::vector<std::uint8_t> p8(c.labels.begin(), c.labels.end());
  std::vector<std::uint16_t> p16(c.labels.begin(), c.labels.end());
  s2.type = io::RawType::u8;
  must(io::itk_write_raw(g_tmp + "/c.png", s2, p8.data()));
  itk_seed(6, "c.png", g_tmp + "/c.png");
  s2.type = io::RawType::u16;
  must(io::itk_write_raw(g_tmp + "/c16.png", s2, p16.data()));
  itk_seed(6, "c16.png", g_tmp + "/c16.png");
  s2.type = io::RawType::u8;
  must(io::itk_write_raw(g_tmp + "/c.tif", s2, p8.data()));
  itk_seed(7, "c.tif", g_tmp + "/c.tif");
  spec.type = io::RawType::u8;
  spec.compress = false;
  must(io::itk_write_raw(g_tmp + "/a.tif", spec, v8.data()));
  itk_seed(7, "a3d.tif", g_tmp + "/a.tif");

  // INR, plain and gzip, 8 and 16 bits.
  must(write_label_image(a, g_tmp + "/a.inr"));
  seed("inr", "a.inr", slurp(g_tmp + "/a.inr"));
  must(write_label_image(b, g_tmp + "/b.inr.gz"));
  seed("inr", "b.inr.gz", slurp(g_tmp + "/b.inr.gz"));
  Image3 big = b;
  big.labels[3] = 4000;
  must(write_label_image(big, g_tmp + "/big.inr"));
  seed("inr", "u16.inr", slurp(g_tmp + "/big.inr"));
}

#ifndef HORD_SEEDS_IMAGES_ONLY
void mesh_seeds() {
  const Image3 a = tiny3(false), b = tiny3(true);
  const Mesh<3> ma = mesh_of(a), mb = mesh_of(b);
  const Mesh<2> mc = mesh_of(tiny2());
  struct Variant {
    std::string harness, ext;
    int msh_version;
    bool binary;
  };
  const Variant variants[] = {{"vtu", "vtu", 41, false},  {"msh", "msh", 41, false}, {"msh", "msh", 41, true},
                              {"msh", "msh", 22, false},  {"msh", "msh", 22, true},  {"medit", "mesh", 41, false}};
  for (const auto& v : variants) {
    MeshWriteOptions o;
    o.msh_version = v.msh_version;
    o.msh_binary = v.binary;
    const std::string tag = v.harness == "msh" ? fmt::format("{}{}", v.msh_version, v.binary ? "b" : "a") : "";
    auto write = [&](const auto& m, const std::string& name) {
      const std::string file = g_tmp + "/" + name + tag + "." + v.ext;
      must(write_mesh(m, file, o));
      seed(v.harness, name + tag + "." + v.ext, prefixed({0}, slurp(file)));
      return file;
    };
    const std::string fa = write(ma, "a");
    write(mb, "b");
    write(mc, "c2d");
    // hord check: the image (INR) and a mesh of it.
    if (v.harness != "msh" || v.binary) {
      must(write_label_image(a, g_tmp + "/check.inr"));
      const std::vector<std::uint8_t> img = slurp(g_tmp + "/check.inr");
      const std::uint8_t format = v.harness == "vtu" ? 0 : v.harness == "msh" ? 1 : 2;
      std::vector<std::uint8_t> in = {format, static_cast<std::uint8_t>(img.size() & 255),
                                      static_cast<std::uint8_t>(img.size() >> 8)};
      in.insert(in.end(), img.begin(), img.end());
      const std::vector<std::uint8_t> mesh = slurp(fa);
      in.insert(in.end(), mesh.begin(), mesh.end());
      seed("check", "a" + tag + "." + v.ext, in);
      in[0] = static_cast<std::uint8_t>(format | 4 | 8);  // --native --mm
      seed("check", "a" + tag + "-native-mm." + v.ext, in);
    }
  }
}

// Mesher cases in the layout of mesher_input.hpp.
void mesher_seeds() {
  auto ball = [](int n, int k) {
    std::vector<std::uint8_t> v;
    const double c = (n - 1) / 2.0;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const double r2 = (x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c);
          v.push_back(static_cast<std::uint8_t>(r2 < c * c ? (x < c ? 1 : k - 1) : 0));
        }
    return v;
  };
  // sizes-1, labels-1, spacing, direction kind + 3 angles, angle, H flags, voxels
  seed("mesher3d", "ball5", prefixed({4, 4, 4, 1, 3, 3, 3, 0, 0, 0, 0, 191, 2}, ball(5, 2)));
  seed("mesher3d", "two6-rot-aniso", prefixed({5, 5, 5, 2, 3, 5, 1, 1, 20, 40, 60, 250, 2}, ball(6, 3)));
  seed("mesher3d", "ball4-mirror-h0-mm", prefixed({3, 3, 3, 1, 1, 3, 7, 2, 0, 5, 1, 120, 8}, ball(4, 2)));
  seed("mesher3d", "ball6-nodec", prefixed({5, 5, 5, 1, 3, 3, 3, 3, 9, 0, 77, 200, 16 | 4}, ball(6, 2)));
  seed("mesher3d", "voxel", prefixed({0, 0, 0, 1, 3, 3, 3, 0, 0, 0, 0, 200, 1}, {1}));
  auto disk = [](int n, int k) {
    std::vector<std::uint8_t> v;
    const double c = (n - 1) / 2.0;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double r2 = (x - c) * (x - c) + (y - c) * (y - c);
        v.push_back(static_cast<std::uint8_t>(r2 < c * c ? (x < c ? 1 : k - 1) : 0));
      }
    return v;
  };
  seed("mesher2d", "disk8", prefixed({7, 7, 1, 3, 3, 0, 0, 0, 0, 250, 2}, disk(8, 2)));
  seed("mesher2d", "disk10-rot-aniso", prefixed({9, 9, 2, 3, 6, 1, 30, 0, 0, 230, 2}, disk(10, 3)));
  seed("mesher2d", "disk6-mirror-h0-mm", prefixed({5, 5, 1, 1, 3, 2, 0, 5, 1, 128, 8}, disk(6, 2)));
  seed("mesher2d", "disk12-nodec", prefixed({11, 11, 1, 3, 3, 3, 70, 0, 0, 255, 16 | 4}, disk(12, 2)));
}

#endif

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_fuzz_seeds OUTDIR\n";
    return 2;
  }
  g_out = argv[1];
  g_tmp = g_out + "/.tmp";
  fs::create_directories(g_tmp);
  try {
    image_seeds();
#ifndef HORD_SEEDS_IMAGES_ONLY
    mesh_seeds();
    mesher_seeds();
#endif
  } catch (const std::exception& e) {
    std::cerr << "make_fuzz_seeds: " << e.what() << "\n";
    return 1;
  }
  fs::remove_all(g_tmp);
  std::cout << "wrote " << g_count << " seeds under " << g_out << "\n";
  return 0;
}
