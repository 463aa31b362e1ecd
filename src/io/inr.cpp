// CGAL's INR ("INRIMAGE-4") format, read and written without ITK.
//
//   #INRIMAGE-4#{
//   XDIM=438            sizes (ZDIM, VDIM default 1)
//   YDIM=353
//   ZDIM=165
//   VDIM=1              values per voxel; > 1 is not a label image
//   TYPE=unsigned fixed (or "signed fixed", "float")
//   PIXSIZE=8 bits      (8, 16, 32, 64)
//   SCALE=2**0          ignored
//   CPU=decm            byte order: decm, pc, alpha little endian; sun, sgi big
//   VX=0.617188         spacing (default 1)
//   TX=...              origin (CGAL's "image offset", default 0)
//   #...                comments, then newlines as padding
//   ##}
//   <raw data, x fastest>
//
// The header is written as a multiple of 256 bytes, but, like CGAL, we read the
// data from right after the "##}" line (CGAL's own sample small-scalar.inr has
// a short header). Origin: CGAL's reader puts the world offset it meshes with in
// TX/TY/TZ (float); XO/YO/ZO are integer "image centre" fields CGAL ignores. We
// read TX..TZ, and XO..ZO only as a fallback when TX..TZ are absent (some tools
// write the origin there); we write TX..TZ. INR has no direction matrix: images
// read are axis-aligned, and writing a rotated image is an error.
// Plain and gzip files both go through zlib (gzread reads plain files as is).
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include <fmt/format.h>

#include "hord/atomic_file.hpp"
#include "io/image_io_internal.hpp"

namespace hord::io {
namespace {

constexpr const char* kMagic = "#INRIMAGE-4#{";
constexpr std::size_t kMaxHeader = 64 * 1024;  // real headers are 256 bytes or a few blocks

class GzIn {
 public:
  explicit GzIn(const std::string& path) {
    f_ = gzopen(path.c_str(), "rb");
    if (!f_) throw Failure(std::string("cannot open: ") + (errno ? std::strerror(errno) : "out of memory"));
    // A large buffer for big images; small files get one their size (allocating
    // 128 kB per tiny file is most of the cost of reading it).
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    gzbuffer(f_, static_cast<unsigned>(ec ? 1 << 17 : std::clamp<std::uintmax_t>(size, 1 << 12, 1 << 17)));
  }
  ~GzIn() {
    if (f_) gzclose(f_);
  }
  GzIn(const GzIn&) = delete;
  GzIn& operator=(const GzIn&) = delete;
  gzFile get() const { return f_; }
  std::string error() const {
    int code = 0;
    const char* msg = gzerror(f_, &code);
    if (code == Z_ERRNO) return std::strerror(errno);
    return msg && *msg ? msg : "read error";
  }

 private:
  gzFile f_ = nullptr;
};

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  std::size_t b = 0;
  while (b < s.size() && (s[b] == ' ' || s[b] == '\t')) ++b;
  return s.substr(b);
}

std::string printable(const std::string& s) {
  std::string out;
  for (char c : s.substr(0, 60)) out += (static_cast<unsigned char>(c) < 32 || c == 127) ? '?' : c;
  return s.size() > 60 ? out + "..." : out;
}

struct Header {
  std::array<std::int64_t, 3> dims{0, 0, 1};
  std::int64_t vdim = 1;
  bool have_x = false, have_y = false;
  enum class Kind { none, unsigned_fixed, signed_fixed, floating } kind = Kind::none;
  int bits = 0;
  std::optional<bool> big_endian;
  std::array<double, 3> spacing{1, 1, 1};
  std::array<std::optional<double>, 3> t{};  // TX TY TZ
  std::array<std::optional<double>, 3> o{};  // XO YO ZO
};

std::int64_t parse_int(const std::string& key, const std::string& v) {
  std::int64_t x = 0;
  const char* end = v.data() + v.size();
  auto [p, ec] = std::from_chars(v.data(), end, x);
  if (ec != std::errc() || p != end) throw Failure(fmt::format("INR header: {} is not an integer: '{}'", key, printable(v)));
  return x;
}

double parse_double(const std::string& key, const std::string& v) {
  double x = 0;
  const char* b = v.data();
  const char* end = v.data() + v.size();
  if (b != end && *b == '+') ++b;
  auto [p, ec] = std::from_chars(b, end, x);
  if (ec != std::errc() || p != end || !std::isfinite(x))
    throw Failure(fmt::format("INR header: {} is not a finite number: '{}'", key, printable(v)));
  return x;
}

// Reads the header lines; leaves the stream at the first data byte.
Header read_header(GzIn& in) {
  Header h;
  std::size_t total = 0;
  bool first = true, ended = false;
  char buf[4096];
  while (!ended) {
    if (total > kMaxHeader)
      throw Failure(fmt::format("INR header has no '##}}' end line within its first {} bytes", kMaxHeader));
    if (!gzgets(in.get(), buf, sizeof buf)) {
      if (first) throw Failure("empty file (not an INR image)");
      int code = 0;
      gzerror(in.get(), &code);
      if (code != Z_OK && code != Z_STREAM_END) throw Failure("cannot read INR header: " + in.error());
      throw Failure("INR header is not terminated by a '##}' line (truncated or corrupt header)");
    }
    const std::string raw = buf;  // stops at an embedded NUL; gztell counts what was consumed
    total = static_cast<std::size_t>(std::max<z_off_t>(gztell(in.get()), 0));
    const std::string line = trim(raw);
    if (first) {
      if (line != kMagic) throw Failure("not an INR image (no '#INRIMAGE-4#{' magic line)");
      first = false;
      continue;
    }
    if (line.rfind("##}", 0) == 0) {
      // The line must be complete: data starts after its newline.
      if (raw.empty() || raw.back() != '\n') throw Failure("INR header: '##}' line is not followed by a newline");
      ended = true;
      continue;
    }
    if (line.empty() || line[0] == '#') continue;  // padding and comments
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;  // CGAL ignores what it does not know
    const std::string key = trim(line.substr(0, eq));
    const std::string val = trim(line.substr(eq + 1));
    if (key == "XDIM") { h.dims[0] = parse_int(key, val); h.have_x = true; }
    else if (key == "YDIM") { h.dims[1] = parse_int(key, val); h.have_y = true; }
    else if (key == "ZDIM") h.dims[2] = parse_int(key, val);
    else if (key == "VDIM") h.vdim = parse_int(key, val);
    else if (key == "VX") h.spacing[0] = parse_double(key, val);
    else if (key == "VY") h.spacing[1] = parse_double(key, val);
    else if (key == "VZ") h.spacing[2] = parse_double(key, val);
    else if (key == "TX") h.t[0] = parse_double(key, val);
    else if (key == "TY") h.t[1] = parse_double(key, val);
    else if (key == "TZ") h.t[2] = parse_double(key, val);
    else if (key == "XO") h.o[0] = parse_double(key, val);
    else if (key == "YO") h.o[1] = parse_double(key, val);
    else if (key == "ZO") h.o[2] = parse_double(key, val);
    else if (key == "TYPE") {
      if (val == "unsigned fixed") h.kind = Header::Kind::unsigned_fixed;
      else if (val == "signed fixed") h.kind = Header::Kind::signed_fixed;
      else if (val == "float") h.kind = Header::Kind::floating;
      else throw Failure(fmt::format("INR header: unknown TYPE '{}' (expected 'unsigned fixed', 'signed fixed' or 'float')", printable(val)));
    } else if (key == "PIXSIZE") {
      const auto sp = val.find(' ');
      const std::string num = val.substr(0, sp);
      if (sp == std::string::npos || trim(val.substr(sp)) != "bits")
        throw Failure(fmt::format("INR header: PIXSIZE must read 'N bits', got '{}'", printable(val)));
      const auto bits = parse_int(key, num);
      if (bits != 8 && bits != 16 && bits != 32 && bits != 64)
        throw Failure(fmt::format("INR header: PIXSIZE of {} bits is not supported (8, 16, 32 or 64)", bits));
      h.bits = static_cast<int>(bits);
    } else if (key == "CPU") {
      if (val == "decm" || val == "pc" || val == "alpha") h.big_endian = false;
      else if (val == "sun" || val == "sgi") h.big_endian = true;
      else throw Failure(fmt::format("INR header: unknown CPU '{}' (decm, pc, alpha, sun or sgi)", printable(val)));
    }
  }
  if (!h.have_x || !h.have_y) throw Failure("INR header lacks XDIM or YDIM");
  if (h.kind == Header::Kind::none) throw Failure("INR header lacks TYPE");
  if (h.bits == 0) throw Failure("INR header lacks PIXSIZE");
  if (h.kind == Header::Kind::floating && h.bits != 32 && h.bits != 64)
    throw Failure(fmt::format("INR header: float voxels of {} bits are not supported (32 or 64)", h.bits));
  if (h.bits > 8 && !h.big_endian) throw Failure("INR header lacks CPU (byte order of multi-byte voxels)");
  if (h.vdim != 1)
    throw Failure(fmt::format("image has {} components per voxel (VDIM={}; RGB/vector images are not label images)",
                              h.vdim, h.vdim));
  for (int a = 0; a < 3; ++a)
    if (!(h.spacing[static_cast<std::size_t>(a)] > 0))
      throw Failure(fmt::format("invalid voxel spacing {} along axis {} (must be finite and > 0)",
                                value_text(h.spacing[static_cast<std::size_t>(a)]), a));
  return h;
}

template <class T>
void convert_chunk(unsigned char* bytes, std::size_t n, bool swap, Label* dst, std::int64_t first,
                   const std::vector<std::int64_t>& dims) {
  if (swap && sizeof(T) > 1)
    for (std::size_t i = 0; i < n; ++i) std::reverse(bytes + i * sizeof(T), bytes + (i + 1) * sizeof(T));
  // memcpy: the chunk buffer has no particular alignment guarantee for T.
  std::vector<T> values(n);
  std::memcpy(values.data(), bytes, n * sizeof(T));
  convert_to_labels(values.data(), n, dst, first, dims);
}

Image3 read_inr_impl(const std::string& path, const ImageReadOptions& options) {
  GzIn in(path);
  const Header h = read_header(in);
  const std::vector<std::int64_t> dims(h.dims.begin(), h.dims.end());
  const std::int64_t voxels = checked_voxel_count(dims, options.max_voxels);
  const std::size_t vsize = static_cast<std::size_t>(h.bits / 8);
  const auto nvox = static_cast<std::size_t>(voxels);
  if (nvox > std::numeric_limits<std::size_t>::max() / vsize) throw Failure("image is too large for memory");
  const std::size_t bytes = nvox * vsize;

  // A plain file can be checked against its size before allocating anything,
  // a gzip file against what its size can hold decompressed.
  {
    std::error_code ec;
    const auto fsize = std::filesystem::file_size(path, ec);
    if (gzdirect(in.get())) {
      const z_off_t pos = gztell(in.get());
      if (!ec && pos >= 0 && fsize < static_cast<std::uintmax_t>(pos) + bytes)
        throw Failure(fmt::format("file is truncated: {} voxels need {} bytes of data but only {} follow the header",
                                  dims_string(dims), bytes, fsize - static_cast<std::uintmax_t>(pos)));
    } else if (!ec && bytes > data_capacity(fsize)) {
      throw Failure(fmt::format("file is truncated: {} voxels need {} bytes of data, more than its {} compressed "
                                "bytes can hold",
                                dims_string(dims), bytes, fsize));
    }
  }

  const bool swap = h.big_endian.value_or(false) != (std::endian::native == std::endian::big);
  Image3 im;
  im.dims = {h.dims[0], h.dims[1], h.dims[2]};
  im.frame = Frame<3>::identity();
  for (std::size_t a = 0; a < 3; ++a) {
    im.frame.spacing[a] = h.spacing[a];
    const bool have_t = h.t[0] || h.t[1] || h.t[2];
    im.frame.origin[a] = have_t ? h.t[a].value_or(0.0) : h.o[a].value_or(0.0);
  }

  // Decompress in chunks and grow the labels as data arrives, so a gzip file
  // whose header promises more than it holds fails without a huge allocation.
  constexpr std::size_t kChunkVoxels = std::size_t(1) << 22;
  std::vector<unsigned char> chunk;
  std::size_t done = 0;
  while (done < nvox) {
    const std::size_t n = std::min(kChunkVoxels, nvox - done);
    chunk.resize(n * vsize);
    std::size_t got = 0;
    while (got < chunk.size()) {
      const int r = gzread(in.get(), chunk.data() + got, static_cast<unsigned>(chunk.size() - got));
      if (r < 0) throw Failure("cannot read voxel data (corrupt file?): " + in.error());
      if (r == 0) {
        int code = 0;
        gzerror(in.get(), &code);
        if (code != Z_OK && code != Z_STREAM_END && code != Z_BUF_ERROR)
          throw Failure("cannot read voxel data (corrupt file?): " + in.error());
        throw Failure(fmt::format("file is truncated: {} voxels need {} bytes of data, got {}", dims_string(dims),
                                  bytes, done * vsize + got));
      }
      got += static_cast<std::size_t>(r);
    }
    im.labels.resize(done + n);
    Label* dst = im.labels.data() + done;
    const auto first = static_cast<std::int64_t>(done);
    switch (h.kind) {
      case Header::Kind::unsigned_fixed:
        switch (h.bits) {
          case 8: convert_chunk<std::uint8_t>(chunk.data(), n, swap, dst, first, dims); break;
          case 16: convert_chunk<std::uint16_t>(chunk.data(), n, swap, dst, first, dims); break;
          case 32: convert_chunk<std::uint32_t>(chunk.data(), n, swap, dst, first, dims); break;
          default: convert_chunk<std::uint64_t>(chunk.data(), n, swap, dst, first, dims); break;
        }
        break;
      case Header::Kind::signed_fixed:
        switch (h.bits) {
          case 8: convert_chunk<std::int8_t>(chunk.data(), n, swap, dst, first, dims); break;
          case 16: convert_chunk<std::int16_t>(chunk.data(), n, swap, dst, first, dims); break;
          case 32: convert_chunk<std::int32_t>(chunk.data(), n, swap, dst, first, dims); break;
          default: convert_chunk<std::int64_t>(chunk.data(), n, swap, dst, first, dims); break;
        }
        break;
      default:
        if (h.bits == 32) convert_chunk<float>(chunk.data(), n, swap, dst, first, dims);
        else convert_chunk<double>(chunk.data(), n, swap, dst, first, dims);
        break;
    }
    done += n;
  }
  return im;
}

// Shortest text that reads back as the same double.
std::string num(double v) { return fmt::format("{}", v); }

}  // namespace

Result<Image3> read_inr(const std::string& path, const ImageReadOptions& options) {
  return catch_failure(path, [&] { return read_inr_impl(path, options); });
}

void write_inr(const Image3& image, const std::string& file, bool gzip) {
  if (!image.frame.direction_is_identity())
    throw Failure("INR cannot store a rotated image (no direction matrix); write NIfTI (.nii, .nii.gz) instead");
  const bool small = std::all_of(image.labels.begin(), image.labels.end(), [](Label l) { return l <= 255; });

  std::string header = kMagic;
  header += fmt::format("\nXDIM={}\nYDIM={}\nZDIM={}\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE={} bits\nSCALE=2**0\n",
                        image.dims[0], image.dims[1], image.dims[2], small ? 8 : 16);
  header += fmt::format("CPU={}\n", std::endian::native == std::endian::big ? "sun" : "decm");
  header += fmt::format("VX={}\nVY={}\nVZ={}\n", num(image.frame.spacing[0]), num(image.frame.spacing[1]),
                        num(image.frame.spacing[2]));
  const auto& o = image.frame.origin;
  if (o[0] != 0 || o[1] != 0 || o[2] != 0)
    header += fmt::format("TX={}\nTY={}\nTZ={}\n", num(o[0]), num(o[1]), num(o[2]));
  header += "#GEOMETRY=CARTESIAN\n";
  // Pad with newlines so that the header, "##}\n" included, fills 256-byte blocks.
  const std::size_t total = (header.size() + 4 + 255) / 256 * 256;
  header.append(total - header.size() - 4, '\n');
  header += "##}\n";

  std::vector<unsigned char> data;
  if (small) {
    data.resize(image.labels.size());
    std::transform(image.labels.begin(), image.labels.end(), data.begin(),
                   [](Label l) { return static_cast<unsigned char>(l); });
  } else {
    data.resize(image.labels.size() * sizeof(Label));
    std::memcpy(data.data(), image.labels.data(), data.size());
  }

  if (!gzip) {
    OutFile out(file);
    out.print(header);
    out.write(data.data(), data.size());
    out.close();
    return;
  }
  gzFile f = gzopen(file.c_str(), "wb6");
  if (!f) throw Failure(std::string("cannot open for writing: ") + std::strerror(errno));
  auto put = [&](const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    while (n > 0) {
      const unsigned k = static_cast<unsigned>(std::min<std::size_t>(n, 1u << 30));
      if (gzwrite(f, c, k) != static_cast<int>(k)) {
        int code = 0;
        const std::string why = gzerror(f, &code);
        gzclose(f);
        throw Failure("write failed: " + (code == Z_ERRNO ? std::string(std::strerror(errno)) : why));
      }
      c += k;
      n -= k;
    }
  };
  put(header.data(), header.size());
  put(data.data(), data.size());
  if (gzclose(f) != Z_OK) throw Failure(std::string("write failed: ") + std::strerror(errno));
}

}  // namespace hord::io
