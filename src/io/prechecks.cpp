// Checks ITK 5.2 does not make, done on the raw files before ITK reads them.
// Each returns quietly when the file is not recognisably of its format (ITK
// then rejects it) and throws Failure when it is but is broken.
//
// NIfTI-1:
//  - niftilib silently turns a size of 0 into 1, so a "7 x 0 x 4" header would
//    read as a 7 x 1 x 4 image;
//  - a truncated .nii.gz reads "successfully" (the missing voxels are left as
//    whatever the buffer held), so we make sure the data is all there by
//    decompressing up to its end (without keeping it) first;
//  - absurd sizes are refused here already, before ITK looks at them.
// MetaImage: MetaIO prints "data not read completely" and ITK carries on, so
//   we compare the data size the header implies with the file.
// TIFF: a file cut inside its chain of page directories reads as an image with
//   fewer pages (libtiff only warns), so we walk the directories and strips.
// NRRD: a header claiming far more data than the file holds is refused before
//   the voxel buffer is allocated (ITK itself reports short data well).
// PNG: ITK 5.2 reads the PNG header without a libpng error handler, so any
//   libpng error there (bad CRC, bad chunk, file cut short) abort()s the whole
//   process. We validate everything libpng reads before the image data.
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "io/image_io_internal.hpp"

namespace hord::io {
namespace {

constexpr std::size_t kHeaderSize = 348, kHeader2Size = 540;  // NIfTI-1, NIfTI-2

template <class T>
T get(const unsigned char* p, bool swap) {
  std::array<unsigned char, sizeof(T)> b;
  std::memcpy(b.data(), p, sizeof(T));
  if (swap) std::reverse(b.begin(), b.end());
  T v;
  std::memcpy(&v, b.data(), sizeof(T));
  return v;
}

struct GzFile {
  gzFile f = nullptr;
  ~GzFile() {
    if (f) gzclose(f);
  }
};

}  // namespace

void nifti_precheck(const std::string& path, bool gzip, std::int64_t max_voxels) {
  GzFile in;
  in.f = gzopen(path.c_str(), "rb");
  if (!in.f) throw Failure(std::string("cannot open: ") + std::strerror(errno));
  {  // only allowed before the first read; small files need no large buffer
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    gzbuffer(in.f, static_cast<unsigned>(ec ? 1 << 17 : std::clamp<std::uintmax_t>(size, 1 << 12, 1 << 17)));
  }
  std::array<unsigned char, kHeader2Size> h{};  // room for a NIfTI-2 header
  const int got = gzread(in.f, h.data(), static_cast<unsigned>(h.size()));
  if (got < static_cast<int>(kHeaderSize)) return;  // too short for NIfTI: ITK will say so

  // ITK 5.2 takes the sform apart with vnl_svd, which abort()s the process on
  // a non-finite matrix (found by fuzz_image, also with NIfTI-2 magic in a
  // NIfTI-1 header): refuse one before ITK sees it, whatever the magic says.
  // The byte order is niftilib's (need_nhdr_swap): dim[0] in 1..7, else the
  // header size; niftilib does not insist on the size being 348.
  const auto d0 = get<std::int16_t>(h.data() + 40, false), d0s = get<std::int16_t>(h.data() + 40, true);
  std::optional<bool> order;
  if (d0 >= 1 && d0 <= 7) order = false;
  else if (d0s >= 1 && d0s <= 7) order = true;
  else if (d0 == 0 && get<std::int32_t>(h.data(), false) == static_cast<std::int32_t>(kHeaderSize)) order = false;
  else if (d0 == 0 && get<std::int32_t>(h.data(), true) == static_cast<std::int32_t>(kHeaderSize)) order = true;
  // Finite is not enough: ITK takes the 4 x 4 sform apart with vnl_svd<float>,
  // which never returns once an entry is beyond about FLT_MAX / 2 (1.7e38;
  // sums overflow inside it; found by fuzz_image). 1e30 leaves room for that,
  // and no image is 1e30 mm across.
  constexpr double kSformLimit = 1e30;
  if (order && h[344] == 'n' && get<std::int16_t>(h.data() + 254, *order) > 0)
    for (int k = 0; k < 12; ++k) {
      const float v = get<float>(h.data() + 280 + 4 * k, *order);
      if (!std::isfinite(v))
        throw Failure("corrupt NIfTI header: the sform (srow_x, srow_y, srow_z) has non-finite entries");
      if (std::abs(v) > kSformLimit)
        throw Failure(fmt::format("corrupt NIfTI header: the sform (srow_x, srow_y, srow_z) has an absurd entry "
                                  "{:g} (beyond +-1e30)", v));
    }
  // niftilib sizes its read by bitpix, ITK its copy by the datatype: a
  // mismatch overflows ITK's buffer (found by fuzz_image, magic "n+3").
  if (order && h[344] == 'n') {
    const int datatype = get<std::int16_t>(h.data() + 70, *order), bitpix = get<std::int16_t>(h.data() + 72, *order);
    static constexpr std::pair<int, int> kBits[] = {{2, 8},      {4, 16},     {8, 32},    {16, 32},   {32, 64},
                                                    {64, 64},    {128, 24},   {256, 8},   {512, 16},  {768, 32},
                                                    {1024, 64},  {1280, 64},  {1536, 128}, {1792, 128}, {2048, 256},
                                                    {2304, 32}};
    for (const auto& [type, bits] : kBits)
      if (type == datatype && bits != bitpix)
        throw Failure(fmt::format("corrupt NIfTI header: bitpix {} does not match datatype {} ({} bits)", bitpix,
                                  datatype, bits));
  }
  for (const bool sw : {false, true}) {
    const auto hsize = get<std::int32_t>(h.data(), sw);
    if (hsize == static_cast<std::int32_t>(kHeader2Size) && got >= static_cast<int>(kHeader2Size) &&
        get<std::int32_t>(h.data() + 348, sw) > 0) {  // NIfTI-2: sform_code, then double srow_x/y/z at 400
      for (int k = 0; k < 12; ++k) {
        const double v = get<double>(h.data() + 400 + 8 * k, sw);
        if (!std::isfinite(v))
          throw Failure("corrupt NIfTI-2 header: the sform (srow_x, srow_y, srow_z) has non-finite entries");
        if (std::abs(v) > kSformLimit)  // ITK keeps it as float: beyond FLT_MAX it is infinite
          throw Failure(fmt::format("corrupt NIfTI-2 header: the sform (srow_x, srow_y, srow_z) has an absurd "
                                    "entry {:g} (beyond +-1e30)", v));
      }
    }
  }

  const auto size_le = get<std::int32_t>(h.data(), false);
  const bool swap = size_le != static_cast<std::int32_t>(kHeaderSize);
  if (swap && get<std::int32_t>(h.data(), true) != static_cast<std::int32_t>(kHeaderSize)) return;
  if (std::memcmp(h.data() + 344, "n+1\0", 4) != 0) return;  // not a single-file NIfTI-1

  const auto ndim = get<std::int16_t>(h.data() + 40, swap);
  if (ndim < 1 || ndim > 7) return;  // ITK rejects it
  std::vector<std::int64_t> dims;
  for (int k = 1; k <= ndim; ++k) dims.push_back(get<std::int16_t>(h.data() + 40 + 2 * k, swap));
  const std::int64_t voxels = checked_voxel_count(dims, max_voxels);

  const auto bitpix = get<std::int16_t>(h.data() + 72, swap);
  const auto vox_offset = get<float>(h.data() + 108, swap);
  if (bitpix <= 0 || bitpix % 8 != 0 || !(vox_offset >= 0 && vox_offset < 1e12f)) return;  // ITK's problem
  const auto voxel_bytes = static_cast<std::uintmax_t>(bitpix / 8);
  const auto data_bytes = static_cast<std::uintmax_t>(voxels) * voxel_bytes;
  const auto needed = static_cast<std::uintmax_t>(vox_offset) + data_bytes;

  if (!gzip || gzdirect(in.f)) {
    std::error_code ec;
    const auto fsize = std::filesystem::file_size(path, ec);
    if (!ec && fsize < needed)
      throw Failure(fmt::format("file is truncated: {} voxels need {} bytes of data but the file has only {} "
                                "bytes after the header",
                                dims_string(dims), data_bytes,
                                fsize > static_cast<std::uintmax_t>(vox_offset) ? fsize - static_cast<std::uintmax_t>(vox_offset) : 0));
    return;
  }
  // Decompress (and discard) up to the end of the voxel data.
  std::uintmax_t have = static_cast<std::uintmax_t>(got);  // what the header read consumed
  std::vector<unsigned char> buf(static_cast<std::size_t>(std::min<std::uintmax_t>(std::uintmax_t(1) << 18, needed - have)));
  while (have < needed) {
    const auto want = static_cast<unsigned>(std::min<std::uintmax_t>(buf.size(), needed - have));
    const int r = gzread(in.f, buf.data(), want);
    if (r <= 0) {
      int code = 0;
      const char* msg = gzerror(in.f, &code);
      if (r < 0 && code != Z_BUF_ERROR)
        throw Failure(fmt::format("corrupt gzip data: {}", code == Z_ERRNO ? std::strerror(errno) : msg));
      const std::uintmax_t data_have =
          have > static_cast<std::uintmax_t>(vox_offset) ? have - static_cast<std::uintmax_t>(vox_offset) : 0;
      throw Failure(fmt::format("file is truncated: {} voxels need {} bytes of data but only {} decompress",
                                dims_string(dims), data_bytes, data_have));
    }
    have += static_cast<std::uintmax_t>(r);
  }
}


// ------------------------------------------------------------- MetaImage --

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string strip(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

// Bytes per value of a MetaIO element type, 0 when unknown.
std::uintmax_t met_size(std::string type) {
  type = lower(type);
  if (type.size() > 6 && type.ends_with("_array")) type.resize(type.size() - 6);
  if (type == "met_char" || type == "met_uchar" || type == "met_ascii_char") return 1;
  if (type == "met_short" || type == "met_ushort") return 2;
  if (type == "met_int" || type == "met_uint" || type == "met_long" || type == "met_ulong" || type == "met_float")
    return 4;
  if (type == "met_long_long" || type == "met_ulong_long" || type == "met_double") return 8;
  return 0;
}

// The text up to the first NUL, as C code sees it.
std::string c_string(const std::string& s) { return s.substr(0, s.find('\0')); }

std::uintmax_t size_or_zero(const std::string& path) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(path, ec);
  return ec ? 0 : n;
}

}  // namespace

std::uintmax_t data_capacity(std::uintmax_t file_bytes, bool compressed) {
  constexpr std::uintmax_t kSlack = 65536;
  const std::uintmax_t ratio = compressed ? 1100 : 1;
  if (file_bytes > (std::numeric_limits<std::uintmax_t>::max() - kSlack) / ratio)
    return std::numeric_limits<std::uintmax_t>::max();
  return file_bytes * ratio + kSlack;
}

std::uintmax_t named_data_file_size(const std::string& header_path, const std::string& name) {
  const std::filesystem::path file = std::filesystem::path(header_path).parent_path() / name;
  std::error_code ec;
  const auto st = std::filesystem::status(file, ec);
  if (!std::filesystem::exists(st))
    throw Failure(fmt::format("data file '{}' named by the header does not exist", file.string()));
  if (!std::filesystem::is_regular_file(st))
    throw Failure(fmt::format("data file '{}' named by the header is not a regular file", file.string()));
  return size_or_zero(file.string());
}

namespace {

// Inflates (and discards) `length` bytes of compressed voxel data at `offset`
// the way MetaIO does (zlib or gzip header): MetaIO 5.2 loops forever on a
// stream that is corrupt or ends early (found by fuzz_image). The image needs
// `bytes`; past them the stream is inflated on to its end, so that its
// checksum is verified too: MetaIO only prints "Uncompress failed" on a
// checksum error and keeps the (corrupt) voxels (found by fuzz_image).
void check_inflates(const std::string& file, std::uintmax_t offset, std::uintmax_t length, std::uintmax_t bytes,
                    const std::string& where) {
  std::ifstream in(file, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(offset));
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK) throw Failure("zlib: cannot initialise");
  std::vector<unsigned char> ibuf(std::size_t(1) << 16), obuf(std::size_t(1) << 16);
  std::uintmax_t left = length, produced = 0;
  std::string error;  // zlib's complaint, when it has one
  for (;;) {
    if (z.avail_in == 0 && left > 0) {
      const auto n = static_cast<std::streamsize>(std::min<std::uintmax_t>(left, ibuf.size()));
      in.read(reinterpret_cast<char*>(ibuf.data()), n);
      const auto got = static_cast<std::uintmax_t>(in.gcount());
      if (got == 0) break;
      left -= got;
      z.next_in = ibuf.data();
      z.avail_in = static_cast<uInt>(got);
    }
    z.next_out = obuf.data();
    z.avail_out = static_cast<uInt>(obuf.size());
    const uInt in_before = z.avail_in;
    const int rc = inflate(&z, Z_NO_FLUSH);
    const uInt out_made = static_cast<uInt>(obuf.size()) - z.avail_out;
    produced += out_made;
    if (rc == Z_STREAM_END) break;
    if (rc != Z_OK && rc != Z_BUF_ERROR) {
      error = z.msg ? z.msg : fmt::format("error {}", rc);
      break;
    }
    if (out_made == 0 && z.avail_in == in_before && (z.avail_in > 0 || left == 0)) break;  // no progress
  }
  inflateEnd(&z);
  if (!error.empty())
    throw Failure(fmt::format("corrupt compressed voxel data in {}: zlib: {} (after {} bytes; the image needs {})",
                              where, error, produced, bytes));
  if (produced < bytes)
    throw Failure(fmt::format("truncated compressed voxel data: {} bytes decompress from {}, the image needs {}",
                              produced, where, bytes));
}

}  // namespace

std::optional<std::uintmax_t> metaimage_precheck(const std::string& path, std::int64_t max_voxels) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::string header(64 * 1024, '\0');
  in.read(header.data(), static_cast<std::streamsize>(header.size()));
  header.resize(static_cast<std::size_t>(in.gcount()));

  std::vector<std::uintmax_t> dims;
  std::uintmax_t channels = 1, value_size = 0;
  bool compressed = false, binary = true;
  std::optional<std::uintmax_t> compressed_size;
  std::intmax_t header_size = 0;
  std::string data_file;
  std::size_t pos = 0, data_at = 0, line_no = 0;
  std::optional<long long> ndims;
  std::set<std::string> seen_keys;
  // The whole file is in `header` when it is shorter: then its last line counts
  // even without a newline (MetaIO reads it so, e.g. an ElementDataFile name).
  const bool whole = header.size() < 64 * 1024;
  while (pos < header.size()) {
    auto nl = header.find('\n', pos);
    if (nl == std::string::npos) {
      if (!whole) return std::nullopt;  // a header beyond 64 kB: ITK's problem
      nl = header.size();
    }
    const std::string line = header.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    // MetaIO's reader (MET_Read) takes a field name up to '=' or ':' (both
    // separate names from values) or the end of the line. A name that ends
    // with the line is unknown to it, and it then skips ahead to the next
    // separator, wherever it is, and takes the value there as that name's:
    // the next field (e.g. an ElementDataFile) vanishes, and the header it
    // reads is no longer the one checked here (a division by zero in
    // MetaImage::ReadStream, found by fuzz_image). Blank lines it skips.
    const auto start = line.find_first_not_of(" \t\r\v\f");
    const auto eq = line.find_first_of("=:");
    if (start != std::string::npos && (eq == std::string::npos || line.find('\r', start) < eq))
      throw Failure(fmt::format("corrupt MetaImage header: line {} is not 'name = value'", line_no));
    // MetaIO copies a field name into a 255-byte buffer unchecked: a longer
    // one overflows it (glibc aborts; found by fuzz_image).
    if ((eq == std::string::npos ? line.size() : eq) >= 255)
      throw Failure("corrupt MetaImage header: a line or field name longer than 254 characters");
    // MetaIO strcpy()s text values (Comment, Name, ObjectType, ...) into
    // 255-byte buffers: a longer one overflows them (glibc aborts). Numbers
    // (a TransformMatrix) it parses, and they may be longer.
    if (eq != std::string::npos) {
      const auto value_at = line.find_first_not_of(" \t", eq + 1);
      if (value_at != std::string::npos && line.size() - value_at >= 255 &&
          line.find_first_not_of("0123456789+-.eE \t\r", value_at) != std::string::npos)
        throw Failure(fmt::format("corrupt MetaImage header: the text on line {} is longer than MetaIO takes (254 "
                                  "characters)", line_no));
    }
    if (eq == std::string::npos) continue;
    // MetaIO compares names and copies values as C strings: a NUL ends them
    // ("ElementDataFile\0\0...NDims = 3%..." is an ElementDataFile; found by fuzz_image).
    const std::string key = lower(strip(c_string(line.substr(0, eq))));
    const std::string val = strip(c_string(line.substr(eq + 1)));
    std::istringstream vs(val);
    // A second NDims or DimSize changes what MetaIO reads after the first (it
    // reads DimSize with the NDims seen so far).
    if ((key == "ndims" || key == "dimsize") && !seen_keys.insert(key).second)
      throw Failure(fmt::format("corrupt MetaImage header: {} is given twice", key == "ndims" ? "NDims" : "DimSize"));
    if (key == "ndims" || key == "elementnumberofchannels") {
      // MetaIO reads NDims values for several fields: a huge NDims makes it
      // loop (nearly) forever (found by fuzz_image). It allows at most 10.
      long long n = 0;
      if (!(vs >> n) || n < 1 || n > (key == "ndims" ? 10 : 1024))
        throw Failure(fmt::format("corrupt MetaImage header: {} = {}", key == "ndims" ? "NDims" : "ElementNumberOfChannels",
                                  val.substr(0, 40)));
      if (key == "elementnumberofchannels") channels = static_cast<std::uintmax_t>(n);
      else ndims = n;
    } else if (key == "dimsize") {
      dims.clear();
      for (std::uintmax_t d; vs >> d;) dims.push_back(d);
      // MetaIO reads NDims numbers, on the following lines if this one has
      // fewer, and the fields there are lost.
      if (ndims && static_cast<long long>(dims.size()) != *ndims)
        throw Failure(fmt::format("corrupt MetaImage header: DimSize has {} sizes for NDims = {}", dims.size(), *ndims));
    } else if (key == "elementtype") {
      value_size = met_size(val);
    } else if (key == "binarydata") {
      binary = lower(val) != "false";
    } else if (key == "compresseddata") {
      compressed = lower(val) == "true";
    } else if (key == "compresseddatasize") {
      std::uintmax_t n = 0;
      if (vs >> n) compressed_size = n;
    } else if (key == "headersize") {
      vs >> header_size;
    } else if (key == "elementdatafile") {
      // An empty name (or one a NUL ends at once) makes MetaIO open the
      // header's folder as the data file; the size it then takes, tellg() of
      // a stream that failed (-1), is allocated (found by fuzz_image).
      if (val.empty()) throw Failure("corrupt MetaImage header: ElementDataFile names no file");
      data_file = val;
      data_at = pos;
      break;
    }
  }
  if (data_file.empty()) return std::nullopt;
  const bool local = lower(data_file) == "local";
  std::optional<std::uintmax_t> capacity;  // of a detached data file
  std::uintmax_t available = 0;
  std::string where = "the file";
  if (local) {
    const auto fsize = size_or_zero(path);
    available = fsize > data_at ? fsize - data_at : 0;
  } else {
    // Several files (LIST, or a printf pattern with a range) would need each
    // checked; label images come in one, so these are refused.
    if (lower(data_file) == "list" || data_file.find('%') != std::string::npos ||
        data_file.find(' ') != std::string::npos)
      throw Failure("MetaImage data split over several files (ElementDataFile = LIST or a pattern) is not "
                    "supported; write the image as one file");
    const auto fsize = named_data_file_size(path, data_file);
    // HeaderSize -1: the data is the end of the file.
    const auto skip = header_size > 0 ? static_cast<std::uintmax_t>(header_size) : 0;
    available = fsize > skip ? fsize - skip : 0;
    capacity = data_capacity(available, compressed || !binary);
    where = "'" + (std::filesystem::path(path).parent_path() / data_file).string() + "'";
  }
  if (dims.empty() || value_size == 0 || channels == 0 || !binary) return capacity;
  std::vector<std::int64_t> sdims;
  for (auto d : dims) {
    if (d > static_cast<std::uintmax_t>(std::numeric_limits<std::int64_t>::max()))
      throw Failure(fmt::format("image size {} is absurd", d));
    sdims.push_back(static_cast<std::int64_t>(d));
  }
  const auto voxels = static_cast<std::uintmax_t>(checked_voxel_count(sdims, max_voxels));
  if (voxels > std::numeric_limits<std::uintmax_t>::max() / (value_size * channels))
    throw Failure(fmt::format("image of {} voxels is too large for memory", dims_string(sdims)));
  const std::uintmax_t bytes = voxels * value_size * channels;
  if (compressed) {
    if (compressed_size && available < *compressed_size)
      throw Failure(fmt::format("file is truncated: the header promises {} bytes of compressed data but {} has {}",
                                *compressed_size, where, available));
    const std::string file = local ? path : (std::filesystem::path(path).parent_path() / data_file).string();
    const std::uintmax_t offset = local ? data_at : (header_size > 0 ? static_cast<std::uintmax_t>(header_size) : 0);
    check_inflates(file, offset, compressed_size ? *compressed_size : available, bytes, where);
  } else if (available < bytes) {
    throw Failure(fmt::format("file is truncated: {} voxels need {} bytes of data but {} has {}",
                              dims_string(sdims), bytes, where, available));
  }
  return capacity;
}

// ------------------------------------------------------------------ TIFF --

namespace {

// What ITK 5.2 takes from a TIFF page to read it (libtiff's defaults when a
// tag is absent).
struct TiffPage {
  std::uintmax_t width = 0, length = 0, bits = 1, samples = 1, planar = 1, sample_format = 1;
  std::optional<std::uintmax_t> photometric, subfile_type;
  bool tiled = false;
  // Reduced-resolution images and masks, which ITK skips in a stack.
  bool ignored() const { return subfile_type && (*subfile_type & 5) != 0; }
  std::string describe() const {
    return fmt::format("{} x {}, {} sample(s) of {} bits, format {}, planar {}, photometric {}{}", width, length,
                       samples, bits, sample_format, planar, photometric ? std::to_string(*photometric) : "none",
                       tiled ? ", tiled" : "");
  }
  bool same_layout(const TiffPage& o) const {
    return width == o.width && length == o.length && bits == o.bits && samples == o.samples && planar == o.planar &&
           sample_format == o.sample_format && photometric == o.photometric && tiled == o.tiled;
  }
};

// ITK 5.2 (TIFFReaderInternal::Initialize, TIFFImageIO::ReadVolume) reads a
// TIFF of several pages as a stack. It counts the slices as the pages whose
// SubFileType is 0 (when there are any; else all the pages it does not skip),
// then reads page k, for every page it does not skip, into slice k of that
// buffer, with the size and pixel format of page 1 into a row buffer sized for
// page k. So a stack must have exactly one slice per page read, the skipped
// pages last, and every page read laid out as page 1; otherwise ITK reads or
// writes past its buffers (a page without ImageWidth: a heap overflow, found
// by fuzz_image).
void check_tiff_stack(const std::vector<TiffPage>& pages) {
  if (pages.size() < 2) return;
  std::size_t subfiles = 0, ignored = 0;
  for (const TiffPage& p : pages) {
    if (p.subfile_type && *p.subfile_type == 0) ++subfiles;
    if (p.ignored()) ++ignored;
  }
  const std::size_t kept = pages.size() - ignored;
  if (kept < 2) return;  // read as one 2D image: the first page
  if (subfiles > 0 && subfiles != kept)
    throw Failure(fmt::format("corrupt TIFF stack: {} of its {} pages are marked as full images (SubFileType 0), "
                              "{} are not (ITK would read {} pages into {} slices)",
                              subfiles, kept, kept - subfiles, kept, subfiles));
  for (std::size_t k = 0; k < kept; ++k)
    if (pages[k].ignored())
      throw Failure(fmt::format("unsupported TIFF stack: page {} is a reduced-resolution image or a mask, before "
                                "the last full page (ITK reads such stacks past their end)", k + 1));
  for (std::size_t k = 1; k < kept; ++k)
    if (!pages[k].same_layout(pages[0]))
      throw Failure(fmt::format("corrupt TIFF stack: page {} ({}) differs from page 1 ({}); every page of a stack "
                                "must have the size and pixel format of the first", k + 1, pages[k].describe(),
                                pages[0].describe()));
}

}  // namespace

void tiff_precheck(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;
  const std::uintmax_t fsize = size_or_zero(path);
  unsigned char hdr[8];
  if (!in.read(reinterpret_cast<char*>(hdr), 8)) return;
  bool swap;
  if (hdr[0] == 'I' && hdr[1] == 'I') swap = std::endian::native == std::endian::big;
  else if (hdr[0] == 'M' && hdr[1] == 'M') swap = std::endian::native == std::endian::little;
  else return;
  if (get<std::uint16_t>(hdr + 2, swap) != 42) return;  // BigTIFF or not TIFF: ITK decides

  auto read_at = [&](std::uintmax_t at, void* dst, std::size_t n) {
    in.clear();
    in.seekg(static_cast<std::streamoff>(at));
    return static_cast<bool>(in.read(static_cast<char*>(dst), static_cast<std::streamsize>(n)));
  };
  // Values of a SHORT or LONG array tag (strip/tile offsets and byte counts).
  auto tag_values = [&](const unsigned char* entry) {
    const auto type = get<std::uint16_t>(entry + 2, swap);
    const auto count = get<std::uint32_t>(entry + 4, swap);
    const std::size_t size = type == 3 ? 2 : type == 4 ? 4 : 0;
    std::vector<std::uintmax_t> out;
    if (size == 0 || count == 0 || count > fsize / size + 1) return out;
    std::vector<unsigned char> raw(count * size);
    if (raw.size() <= 4) {
      std::memcpy(raw.data(), entry + 8, raw.size());
    } else if (!read_at(get<std::uint32_t>(entry + 8, swap), raw.data(), raw.size())) {
      throw Failure("file is truncated: a TIFF strip table lies beyond the end of the file");
    }
    for (std::size_t i = 0; i < count; ++i)
      out.push_back(size == 2 ? get<std::uint16_t>(raw.data() + 2 * i, swap)
                              : get<std::uint32_t>(raw.data() + 4 * i, swap));
    return out;
  };

  std::vector<TiffPage> pages;

  std::uintmax_t ifd = get<std::uint32_t>(hdr + 4, swap);
  std::set<std::uintmax_t> seen;
  for (int page = 1; ifd != 0; ++page) {
    if (!seen.insert(ifd).second) throw Failure("corrupt TIFF: its page directories form a loop");
    unsigned char cnt[2];
    if (ifd + 2 > fsize || !read_at(ifd, cnt, 2))
      throw Failure(fmt::format("file is truncated: TIFF page {} (directory at byte {}) lies beyond the end of "
                                "the file ({} bytes)", page, ifd, fsize));
    const auto n = get<std::uint16_t>(cnt, swap);
    const std::uintmax_t dir_bytes = std::uintmax_t(n) * 12 + 4;
    if (dir_bytes > fsize - ifd - 2)
      throw Failure(fmt::format("file is truncated: TIFF page {} directory is cut off", page));
    std::vector<unsigned char> entries(dir_bytes);
    if (!read_at(ifd + 2, entries.data(), entries.size()))
      throw Failure(fmt::format("file is truncated: TIFF page {} directory is cut off", page));
    std::vector<std::uintmax_t> offsets, counts;
    TiffPage& pg = pages.emplace_back();
    std::set<std::uint16_t> tags;  // libtiff ignores all but the first entry of a tag
    for (std::size_t e = 0; e < n; ++e) {
      const unsigned char* entry = entries.data() + 12 * e;
      const auto tag = get<std::uint16_t>(entry, swap);
      const bool first = tags.insert(tag).second;
      // DateTime is 20 ASCII bytes by the standard; libtiff keeps a shorter
      // one as it is, and ITK 5.2 then copies 20 bytes out of it (a heap
      // overflow, found by fuzz_image).
      if (tag == 306 && (get<std::uint16_t>(entry + 2, swap) != 2 || get<std::uint32_t>(entry + 4, swap) < 20))
        throw Failure(fmt::format("corrupt TIFF: page {} has a DateTime tag that is not 20 characters", page));
      // ITK 5.2 strlen()s every ASCII tag, and libtiff keeps those of unknown
      // tags as they are: one without a NUL is read past (found by fuzz_image).
      // The count and offset are checked against the file before anything is
      // allocated: a 230-byte file declaring a DateTime of 1.67e9 characters
      // made this check allocate (and zero) 1.67 GB (found by fuzz_image).
      if (get<std::uint16_t>(entry + 2, swap) == 2) {
        const std::uintmax_t count = get<std::uint32_t>(entry + 4, swap);
        const std::uintmax_t at = get<std::uint32_t>(entry + 8, swap);
        if (count > 4 && (count > fsize || at > fsize - count))
          throw Failure(fmt::format("file is truncated: TIFF page {} has a text tag ({}) of {} bytes at byte {}, "
                                    "beyond the end of the file ({} bytes)", page, tag, count, at, fsize));
        std::vector<unsigned char> text(count);
        if (count > 4 && !read_at(at, text.data(), count))
          throw Failure(fmt::format("file is truncated: TIFF page {} has a text tag ({}) beyond the end of the "
                                    "file", page, tag));
        // (Nothing copied for count 0: data() is null then; UBSan, found by fuzz_image.)
        if (count > 0 && count <= 4) std::memcpy(text.data(), entry + 8, count);
        if (std::find(text.begin(), text.end(), 0) == text.end())  // also when empty
          throw Failure(fmt::format("corrupt TIFF: page {} has a text tag ({}) that is not NUL-terminated", page, tag));
      }
      if (!first) continue;
      if (tag == 273 || tag == 324) offsets = tag_values(entry);
      if (tag == 279 || tag == 325) counts = tag_values(entry);
      if (tag == 322 || tag == 323 || tag == 324 || tag == 325) pg.tiled = true;
      const auto value = [&] {  // the first value of a SHORT or LONG tag
        const auto v = tag_values(entry);
        return v.empty() ? std::optional<std::uintmax_t>() : v.front();
      };
      switch (tag) {
        case 254: pg.subfile_type = value(); break;
        case 256: pg.width = value().value_or(0); break;
        case 257: pg.length = value().value_or(0); break;
        case 258: pg.bits = value().value_or(1); break;
        case 262: pg.photometric = value(); break;
        case 277: pg.samples = value().value_or(1); break;
        case 284: pg.planar = value().value_or(1); break;
        case 339: pg.sample_format = value().value_or(1); break;
        default: break;
      }
    }
    for (std::size_t k = 0; k < std::min(offsets.size(), counts.size()); ++k)
      if (offsets[k] + counts[k] > fsize)
        throw Failure(fmt::format("file is truncated: TIFF page {} data (bytes {}..{}) lies beyond the end of the "
                                  "file ({} bytes)", page, offsets[k], offsets[k] + counts[k], fsize));
    ifd = get<std::uint32_t>(entries.data() + 12 * std::size_t(n), swap);
    if (pages.size() > 65535) throw Failure("TIFF with more than 65535 pages is not supported");
  }
  check_tiff_stack(pages);
}

// ------------------------------------------------------------------- PNG --

constexpr std::uintmax_t kDeflateMaxRatio = 1100;  // deflate's limit is ~1032:1

void png_precheck(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;
  const std::uintmax_t fsize = size_or_zero(path);
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  unsigned char sig[8];
  if (!in.read(reinterpret_cast<char*>(sig), 8) || std::memcmp(sig, kSignature, 8) != 0) return;  // ITK decides

  const bool big = std::endian::native == std::endian::big;
  constexpr std::uint32_t kMax31 = 0x7fffffffu;
  constexpr std::uint32_t kUserMax = 1000000;  // libpng's default width/height limit
  std::uintmax_t pos = 8;
  bool have_plte = false;
  int colour_type = -1;
  std::uint32_t width = 0, height = 0;
  std::uintmax_t raw_bytes = 0;  // filtered rows, as compressed in IDAT
  for (int index = 0;; ++index) {
    unsigned char head[8];
    if (pos + 8 > fsize || !in.read(reinterpret_cast<char*>(head), 8))
      throw Failure("corrupt PNG: file ends before the image data (truncated?)");
    const auto length = get<std::uint32_t>(head, !big);
    std::string type(reinterpret_cast<const char*>(head + 4), 4);
    for (char c : type)
      if (!std::isalpha(static_cast<unsigned char>(c)))
        throw Failure(fmt::format("corrupt PNG: invalid chunk type at byte {}", pos + 4));
    if (length > kMax31) throw Failure(fmt::format("corrupt PNG: chunk {} has an invalid length", type));
    if (pos + 12 + length > fsize)
      throw Failure(fmt::format("corrupt PNG: chunk {} runs past the end of the file (truncated?)", type));
    if (type == "IDAT") {
      if (index == 0) throw Failure("corrupt PNG: does not start with a valid IHDR chunk");
      if (colour_type == 3 && !have_plte) throw Failure("corrupt PNG: palette image without a palette");
      // Deflate expands at most ~1032:1, so a header claiming far more pixels
      // than the file could hold is refused before anything is allocated.
      if (raw_bytes > (fsize - pos) * kDeflateMaxRatio + 1024)
        throw Failure(fmt::format("file is truncated: a {} x {} PNG needs {} bytes of pixel data, more than its {} "
                                  "bytes can hold", width, height, raw_bytes, fsize));
      return;  // from here on ITK handles errors itself
    }
    std::vector<unsigned char> data(length + 4);
    if (!in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(data.size())))
      throw Failure("corrupt PNG: cannot read chunk " + type);
    auto crc = crc32(0L, Z_NULL, 0);
    crc = crc32(crc, head + 4, 4);
    crc = crc32(crc, data.data(), length);
    if (crc != get<std::uint32_t>(data.data() + length, !big))
      throw Failure(fmt::format("corrupt PNG: CRC error in chunk {}", type));
    const bool critical = std::isupper(static_cast<unsigned char>(type[0]));
    if (index == 0) {
      if (type != "IHDR" || length != 13) throw Failure("corrupt PNG: does not start with a valid IHDR chunk");
      const auto w = get<std::uint32_t>(data.data(), !big);
      const auto h = get<std::uint32_t>(data.data() + 4, !big);
      const int depth = data[8];
      colour_type = data[9];
      width = w;
      height = h;
      const int channels = colour_type == 2 ? 3 : colour_type == 4 ? 2 : colour_type == 6 ? 4 : 1;
      raw_bytes = std::uintmax_t(h) * (1 + (std::uintmax_t(w) * channels * depth + 7) / 8);
      if (w == 0 || h == 0) throw Failure("image has size 0 in its PNG header");
      if (w > kUserMax || h > kUserMax)
        throw Failure(fmt::format("PNG of {} x {} pixels is larger than libpng accepts (1000000)", w, h));
      const bool ok_depth = (colour_type == 0 && (depth == 1 || depth == 2 || depth == 4 || depth == 8 || depth == 16)) ||
                            (colour_type == 3 && (depth == 1 || depth == 2 || depth == 4 || depth == 8)) ||
                            ((colour_type == 2 || colour_type == 4 || colour_type == 6) && (depth == 8 || depth == 16));
      if (!ok_depth || data[10] != 0 || data[11] != 0 || data[12] > 1)
        throw Failure("corrupt PNG: invalid IHDR (bit depth, colour type, compression, filter or interlace)");
    } else if (type == "IHDR") {
      throw Failure("corrupt PNG: duplicate IHDR chunk");
    } else if (type == "PLTE") {
      if (have_plte) throw Failure("corrupt PNG: duplicate PLTE chunk");
      if (colour_type == 3 && (length == 0 || length % 3 != 0 || length > 768))
        throw Failure("corrupt PNG: invalid palette");
      have_plte = true;
    } else if (type == "IEND") {
      throw Failure("corrupt PNG: no image data");
    } else if (critical) {
      throw Failure(fmt::format("corrupt PNG: unknown critical chunk {}", type));
    }
    pos += 12 + length;
  }
}

// ------------------------------------------------------------------ NRRD --

std::optional<std::uintmax_t> nrrd_precheck(const std::string& path, std::int64_t max_voxels) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::string header(64 * 1024, '\0');
  in.read(header.data(), static_cast<std::streamsize>(header.size()));
  header.resize(static_cast<std::size_t>(in.gcount()));
  if (header.rfind("NRRD000", 0) != 0) return std::nullopt;

  std::vector<std::int64_t> dims;
  std::uintmax_t value_size = 0;
  std::string encoding;
  bool detached = false, skips = false;
  std::string data_file;
  std::size_t pos = header.find('\n');
  std::size_t data_at = 0;
  const bool whole = header.size() < 64 * 1024;  // then the last line counts without a newline
  while (pos != std::string::npos && pos + 1 < header.size()) {
    auto nl = header.find('\n', pos + 1);
    if (nl == std::string::npos) {
      if (!whole) return std::nullopt;
      nl = header.size();
    }
    std::string line = header.substr(pos + 1, nl - pos - 1);
    pos = nl;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) {
      data_at = nl + 1;
      break;
    }
    if (line[0] == '#') continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = lower(strip(c_string(line.substr(0, colon))));  // as teem reads it
    std::string val = strip(c_string(line.substr(colon + 1)));
    if (!val.empty() && val[0] == '=') continue;  // "key:=value" pairs
    std::istringstream vs(val);
    if (key == "sizes") {
      for (std::int64_t d; vs >> d;) dims.push_back(d);
    } else if (key == "type") {
      const std::string t = lower(val);
      if (t == "uchar" || t == "unsigned char" || t == "uint8" || t == "uint8_t" || t == "signed char" ||
          t == "int8" || t == "int8_t")
        value_size = 1;
      else if (t.find("short") != std::string::npos || t.find("int16") != std::string::npos)
        value_size = 2;
      else if (t == "float" || t == "int" || t == "signed int" || t == "unsigned int" || t == "uint" ||
               t.find("int32") != std::string::npos)
        value_size = 4;
      else if (t == "double" || t.find("long") != std::string::npos || t.find("int64") != std::string::npos)
        value_size = 8;
    } else if (key == "encoding") {
      encoding = lower(val);
    } else if (key == "data file" || key == "datafile") {
      detached = true;
      data_file = val;
    } else if (key == "line skip" || key == "lineskip" || key == "byte skip" || key == "byteskip") {
      skips = true;
    }
  }
  std::optional<std::uintmax_t> capacity;
  if (detached) {
    if (lower(data_file) == "list" || data_file.find(' ') != std::string::npos ||
        data_file.find('%') != std::string::npos)
      throw Failure("NRRD data split over several files (data file: LIST or a pattern) is not supported; write "
                    "the image as one file");
    capacity = data_capacity(named_data_file_size(path, data_file), encoding != "raw");
  }
  if (data_at == 0 || dims.empty() || detached || skips || value_size == 0) return capacity;
  const auto voxels = static_cast<std::uintmax_t>(checked_voxel_count(dims, max_voxels));
  if (voxels > std::numeric_limits<std::uintmax_t>::max() / value_size) return capacity;
  const std::uintmax_t bytes = voxels * value_size;
  const std::uintmax_t fsize = size_or_zero(path);
  const std::uintmax_t have = fsize > data_at ? fsize - data_at : 0;
  if (encoding == "raw" && have < bytes)
    throw Failure(fmt::format("file is truncated: {} voxels need {} bytes of data but the file has {}",
                              dims_string(dims), bytes, have));
  if ((encoding == "gzip" || encoding == "gz") && bytes > have * kDeflateMaxRatio + 1024)
    throw Failure(fmt::format("file is truncated: {} voxels need {} bytes of data, more than its {} compressed "
                              "bytes can hold", dims_string(dims), bytes, have));
  return capacity;
}

}  // namespace hord::io
