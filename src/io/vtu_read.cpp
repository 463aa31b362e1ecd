// VTK XML UnstructuredGrid reader.
//
// The XML part is read by a small tag scanner (no XML library): the raw
// appended section that follows <AppendedData encoding="raw"> is not valid
// XML, so scanning stops there and arrays are located by their offsets.
// Supported: format ascii / binary (inline base64) / appended (raw or base64),
// header_type UInt32 / UInt64, vtkZLibDataCompressor (blocked zlib: header
// [nblocks, blocksize, lastblocksize, compsize_1..n]), either byte order, any
// numeric array type. Every size read from the file is checked against what
// the file can hold before memory is allocated.
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>
#include <utility>

#include "io/base64.hpp"
#include "io/mesh_io_impl.hpp"
#include "io/text_scan.hpp"

namespace hord::io {

namespace {

enum class VType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32, Float64 };

std::optional<VType> parse_vtype(std::string_view s) {
  static constexpr std::pair<std::string_view, VType> kNames[] = {
      {"Int8", VType::Int8},     {"UInt8", VType::UInt8},     {"Int16", VType::Int16},
      {"UInt16", VType::UInt16}, {"Int32", VType::Int32},     {"UInt32", VType::UInt32},
      {"Int64", VType::Int64},   {"UInt64", VType::UInt64},   {"Float32", VType::Float32},
      {"Float64", VType::Float64}, {"Char", VType::Int8},     {"UnsignedChar", VType::UInt8}};
  for (const auto& [n, t] : kNames)
    if (n == s) return t;
  return std::nullopt;
}

std::size_t vtype_size(VType t) {
  switch (t) {
    case VType::Int8:
    case VType::UInt8: return 1;
    case VType::Int16:
    case VType::UInt16: return 2;
    case VType::Int32:
    case VType::UInt32:
    case VType::Float32: return 4;
    default: return 8;
  }
}

struct Attr {
  std::string_view name;
  std::string value;
};

struct Tag {
  std::string_view name;
  std::vector<Attr> attrs;
  bool self_closing = false;
  const std::string* get(std::string_view key) const {
    for (const auto& a : attrs)
      if (a.name == key) return &a.value;
    return nullptr;
  }
};

enum class DataFormat { Ascii, Binary, Appended };

struct ArrayInfo {
  std::string name;
  std::string where;  // for messages: "Points", "Cells/offsets", "CellData/material"
  VType type = VType::Float64;
  std::uint64_t components = 1;
  DataFormat format = DataFormat::Ascii;
  std::uint64_t offset = 0;
  std::size_t content_begin = 0, content_end = 0;  // inline text
  bool has_content = false;
};

struct PieceInfo {
  std::uint64_t num_points = 0, num_cells = 0;
  std::optional<ArrayInfo> points, connectivity, offsets, types;
  std::deque<ArrayInfo> cell_arrays;  // deques: the scanner keeps a pointer to the open one
};

struct VtuFile {
  std::string_view text;
  bool big_endian = false;
  bool header64 = false;
  bool zlib = false;
  bool have_appended = false;
  bool appended_base64 = false;
  std::size_t appended_base = 0;  // first byte after '_'
  std::deque<PieceInfo> pieces;  // (a crafted file may open pieces and arrays inside it; found by fuzz_vtu)
};

std::uint64_t parse_u64(const std::string& s, const char* what) {
  std::uint64_t v = 0;
  std::size_t b = 0, e = s.size();
  while (b < e && is_space(s[b])) ++b;
  while (e > b && is_space(s[e - 1])) --e;
  const auto r = std::from_chars(s.data() + b, s.data() + e, v);
  if (b == e || r.ec != std::errc() || r.ptr != s.data() + e)
    throw Failure(fmt::format("invalid {} \"{}\"", what, excerpt(s)));
  return v;
}

std::string decode_entities(std::string_view v) {
  std::string out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] == '&') {
      static constexpr std::pair<std::string_view, char> kEnt[] = {
          {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
      bool done = false;
      for (const auto& [e, c] : kEnt)
        if (v.substr(i, e.size()) == e) {
          out += c;
          i += e.size() - 1;
          done = true;
          break;
        }
      if (done) continue;
    }
    out += v[i];
  }
  return out;
}

// The XML scanner. Fills VtuFile from the tags up to <AppendedData>.
class Scanner {
 public:
  explicit Scanner(std::string_view text) : t_(text), cur_(text) {}

  VtuFile run() {
    VtuFile f;
    f.text = t_;
    std::size_t p = 0;
    if (t_.size() >= 3 && t_.substr(0, 3) == "\xEF\xBB\xBF") p = 3;  // UTF-8 BOM
    while (p < t_.size() && is_space(t_[p])) ++p;
    if (p >= t_.size() || t_[p] != '<') throw Failure("not an XML file (does not start with '<')");
    bool seen_vtkfile = false;
    std::vector<std::string_view> stack;
    ArrayInfo* open_array = nullptr;  // DataArray whose character data we want
    std::size_t open_array_depth = 0;
    // Which array list a DataArray belongs to.
    while (true) {
      const std::size_t lt = t_.find('<', p);
      // Character data between tags.
      const std::size_t text_end = lt == std::string_view::npos ? t_.size() : lt;
      if (open_array && stack.size() == open_array_depth) {
        std::size_t b = p, e = text_end;
        while (b < e && is_space(t_[b])) ++b;
        while (e > b && is_space(t_[e - 1])) --e;
        if (b < e) {
          if (open_array->has_content)
            fail(b, fmt::format("unexpected second text block in DataArray \"{}\"", excerpt(open_array->name)));
          open_array->has_content = true;
          open_array->content_begin = b;
          open_array->content_end = e;
        }
      }
      if (lt == std::string_view::npos) break;
      p = lt;
      if (starts(p, "<?")) {
        p = skip_past(p, "?>", "processing instruction");
        continue;
      }
      if (starts(p, "<!--")) {
        p = skip_past(p, "-->", "comment");
        continue;
      }
      if (starts(p, "<![CDATA[")) fail(p, "CDATA sections are not supported");
      if (starts(p, "<!")) {
        p = skip_past(p, ">", "declaration");
        continue;
      }
      if (starts(p, "</")) {
        std::size_t q = p + 2;
        const std::string_view name = read_name(q);
        while (q < t_.size() && is_space(t_[q])) ++q;
        if (q >= t_.size() || t_[q] != '>') fail(p, "truncated or malformed end tag");
        if (stack.empty() || stack.back() != name)
          fail(p, fmt::format("mismatched </{}>", excerpt(name)));
        if (open_array && stack.size() == open_array_depth) open_array = nullptr;
        stack.pop_back();
        p = q + 1;
        continue;
      }
      Tag tag;
      p = read_tag(p, tag);
      const std::string_view parent = stack.empty() ? std::string_view{} : stack.back();
      const std::string_view grand = stack.size() >= 2 ? stack[stack.size() - 2] : std::string_view{};
      if (tag.name == "VTKFile") {
        seen_vtkfile = true;
        const std::string* type = tag.get("type");
        if (!type || *type != "UnstructuredGrid")
          throw Failure(fmt::format("not a VTK UnstructuredGrid file (type=\"{}\")", type ? excerpt(*type) : ""));
        if (const auto* bo = tag.get("byte_order")) {
          if (*bo == "BigEndian") f.big_endian = true;
          else if (*bo != "LittleEndian") throw Failure(fmt::format("unknown byte_order \"{}\"", excerpt(*bo)));
        }
        if (const auto* ht = tag.get("header_type")) {
          if (*ht == "UInt64") f.header64 = true;
          else if (*ht != "UInt32") throw Failure(fmt::format("unsupported header_type \"{}\"", excerpt(*ht)));
        }
        if (const auto* c = tag.get("compressor")) {
          if (*c == "vtkZLibDataCompressor") f.zlib = true;
          else if (!c->empty())
            throw Failure(fmt::format("unsupported compressor \"{}\" (only vtkZLibDataCompressor)", excerpt(*c)));
        }
      } else if (tag.name == "Piece" && parent == "UnstructuredGrid") {
        PieceInfo piece;
        const std::string* np = tag.get("NumberOfPoints");
        const std::string* nc = tag.get("NumberOfCells");
        if (!np || !nc) fail(p, "Piece without NumberOfPoints/NumberOfCells");
        piece.num_points = parse_u64(*np, "NumberOfPoints");
        piece.num_cells = parse_u64(*nc, "NumberOfCells");
        f.pieces.push_back(std::move(piece));
      } else if (tag.name == "DataArray" && grand == "Piece" && !f.pieces.empty()) {
        PieceInfo& piece = f.pieces.back();
        ArrayInfo a = array_info(tag, p);
        ArrayInfo* slot = nullptr;
        if (parent == "Points") {
          a.where = "Points";
          if (!piece.points) slot = &piece.points.emplace(std::move(a));
        } else if (parent == "Cells") {
          a.where = "Cells/" + a.name;
          if (a.name == "connectivity") slot = &piece.connectivity.emplace(std::move(a));
          else if (a.name == "offsets") slot = &piece.offsets.emplace(std::move(a));
          else if (a.name == "types") slot = &piece.types.emplace(std::move(a));
        } else if (parent == "CellData") {
          a.where = "CellData/" + a.name;
          piece.cell_arrays.push_back(std::move(a));
          slot = &piece.cell_arrays.back();
        }
        if (slot && !tag.self_closing) {
          open_array = slot;
          open_array_depth = stack.size() + 1;
        }
      } else if (tag.name == "AppendedData") {
        const std::string* enc = tag.get("encoding");
        if (!enc || *enc == "raw") f.appended_base64 = false;
        else if (*enc == "base64") f.appended_base64 = true;
        else throw Failure(fmt::format("unknown AppendedData encoding \"{}\"", excerpt(*enc)));
        const std::size_t us = t_.find('_', p);
        if (us == std::string_view::npos) fail(p, "AppendedData without its '_' marker");
        f.have_appended = true;
        f.appended_base = us + 1;
        break;  // binary from here on
      }
      if (!tag.self_closing) stack.push_back(tag.name);
    }
    if (!seen_vtkfile) throw Failure("no <VTKFile> element");
    if (!f.have_appended && !stack.empty())
      throw Failure(fmt::format("truncated XML: <{}> is never closed", excerpt(stack.back())));
    if (f.pieces.empty()) throw Failure("no <Piece> in <UnstructuredGrid>");
    return f;
  }

 private:
  bool starts(std::size_t p, std::string_view s) const { return t_.substr(p, s.size()) == s; }

  std::size_t skip_past(std::size_t p, std::string_view end, const char* what) const {
    const std::size_t q = t_.find(end, p);
    if (q == std::string_view::npos) fail(p, fmt::format("truncated XML: unterminated {}", what));
    return q + end.size();
  }

  [[noreturn]] void fail(std::size_t p, const std::string& msg) const {
    throw Failure(fmt::format("line {}: {}", cur_.line_of(p), msg));
  }

  std::string_view read_name(std::size_t& q) const {
    const std::size_t b = q;
    while (q < t_.size() && !is_space(t_[q]) && t_[q] != '>' && t_[q] != '/' && t_[q] != '=' && t_[q] != '<') ++q;
    return t_.substr(b, q - b);
  }

  std::size_t read_tag(std::size_t p, Tag& tag) const {
    std::size_t q = p + 1;
    tag.name = read_name(q);
    if (tag.name.empty()) fail(p, "malformed tag");
    for (;;) {
      while (q < t_.size() && is_space(t_[q])) ++q;
      if (q >= t_.size()) fail(p, fmt::format("truncated XML in <{}>", excerpt(tag.name)));
      if (t_[q] == '>') return q + 1;
      if (t_[q] == '/') {
        if (q + 1 < t_.size() && t_[q + 1] == '>') {
          tag.self_closing = true;
          return q + 2;
        }
        fail(q, "malformed tag");
      }
      const std::string_view an = read_name(q);
      if (an.empty()) fail(q, fmt::format("malformed attribute in <{}>", excerpt(tag.name)));
      while (q < t_.size() && is_space(t_[q])) ++q;
      if (q >= t_.size() || t_[q] != '=') fail(q, fmt::format("attribute {} without a value", excerpt(an)));
      ++q;
      while (q < t_.size() && is_space(t_[q])) ++q;
      if (q >= t_.size() || (t_[q] != '"' && t_[q] != '\'')) fail(q, "attribute value is not quoted");
      const char quote = t_[q++];
      const std::size_t e = t_.find(quote, q);
      if (e == std::string_view::npos) fail(q, "truncated XML: unterminated attribute value");
      tag.attrs.push_back({an, decode_entities(t_.substr(q, e - q))});
      q = e + 1;
    }
  }

  ArrayInfo array_info(const Tag& tag, std::size_t p) const {
    ArrayInfo a;
    if (const auto* n = tag.get("Name")) a.name = *n;
    const std::string* type = tag.get("type");
    if (!type) fail(p, fmt::format("DataArray \"{}\" without a type", excerpt(a.name)));
    const auto vt = parse_vtype(*type);
    if (!vt) fail(p, fmt::format("DataArray \"{}\" has unsupported type \"{}\"", excerpt(a.name), excerpt(*type)));
    a.type = *vt;
    if (const auto* c = tag.get("NumberOfComponents")) a.components = parse_u64(*c, "NumberOfComponents");
    const std::string* format = tag.get("format");
    if (!format || *format == "ascii") a.format = DataFormat::Ascii;
    else if (*format == "binary") a.format = DataFormat::Binary;
    else if (*format == "appended") a.format = DataFormat::Appended;
    else fail(p, fmt::format("DataArray \"{}\" has unknown format \"{}\"", excerpt(a.name), excerpt(*format)));
    if (a.format == DataFormat::Appended) {
      const std::string* off = tag.get("offset");
      if (!off) fail(p, fmt::format("appended DataArray \"{}\" without an offset", excerpt(a.name)));
      a.offset = parse_u64(*off, "offset");
    }
    return a;
  }

  std::string_view t_;
  TextCursor cur_;  // only for line numbers
};

// ---- binary payloads --------------------------------------------------------

struct Bytes {
  const unsigned char* data = nullptr;
  std::size_t size = 0;
  std::vector<unsigned char> own;
  void adopt() {
    data = own.data();
    size = own.size();
  }
};

// Sequential bytes of one array: raw appended data or base64 text.
class Source {
 public:
  Source(std::string_view raw, std::size_t pos) : raw_(true), cur_(raw, pos), b64_({}) {}
  explicit Source(Base64Reader b) : raw_(false), cur_({}), b64_(b) {}

  std::size_t max_remaining() const { return raw_ ? cur_.remaining() : b64_.max_remaining(); }

  std::uint64_t header(bool h64, bool swap) {
    unsigned char b[8];
    const std::size_t n = h64 ? 8 : 4;
    read(b, n);
    if (swap) std::reverse(b, b + n);
    if (h64) {
      std::uint64_t v;
      std::memcpy(&v, b, 8);
      return v;
    }
    std::uint32_t v;
    std::memcpy(&v, b, 4);
    return v;
  }

  // n bytes: a view into the file (raw) or decoded into out.own.
  void take(std::size_t n, Bytes& out) {
    if (raw_) {
      cur_.need(n, "array data");
      out.data = reinterpret_cast<const unsigned char*>(cur_.ptr());
      out.size = n;
      cur_.skip(n, "array data");
    } else {
      out.own.resize(n);
      b64_.read(out.own.data(), n);
      out.adopt();
    }
  }

 private:
  void read(unsigned char* dst, std::size_t n) {
    if (raw_) {
      cur_.need(n, "array header");
      std::memcpy(dst, cur_.ptr(), n);
      cur_.skip(n, "array header");
    } else {
      b64_.read(dst, n);
    }
  }
  bool raw_;
  ByteCursor cur_;
  Base64Reader b64_;
};

// zlib cannot expand data by more than about 1032:1; anything claiming more
// is a corrupt header, refused before allocating.
constexpr std::uint64_t kMaxZlibRatio = 1100;

Bytes binary_payload(const VtuFile& f, const ArrayInfo& a) {
  Source src = [&] {
    if (a.format == DataFormat::Appended) {
      if (!f.have_appended) throw Failure(fmt::format("{}: appended array but no <AppendedData>", a.where));
      if (a.offset > f.text.size() - f.appended_base)
        throw Failure(fmt::format("{}: appended offset {} is beyond the end of the file (truncated?)", a.where, a.offset));
      const std::size_t at = f.appended_base + static_cast<std::size_t>(a.offset);
      return f.appended_base64 ? Source(Base64Reader(f.text, at)) : Source(f.text, at);
    }
    if (!a.has_content) throw Failure(fmt::format("{}: binary DataArray without data", a.where));
    return Source(Base64Reader(f.text.substr(0, a.content_end), a.content_begin));
  }();
  const bool swap = f.big_endian;
  const std::size_t hsize = f.header64 ? 8 : 4;
  Bytes out;
  if (!f.zlib) {
    const std::uint64_t n = src.header(f.header64, swap);
    if (n > src.max_remaining())
      throw Failure(fmt::format("{}: array of {} bytes, but the file has only {} left (truncated?)", a.where, n,
                                src.max_remaining()));
    src.take(static_cast<std::size_t>(n), out);
    return out;
  }
  const std::uint64_t nblocks = src.header(f.header64, swap);
  const std::uint64_t block = src.header(f.header64, swap);
  const std::uint64_t last = src.header(f.header64, swap);
  if (nblocks > src.max_remaining() / hsize)
    throw Failure(fmt::format("{}: compression header claims {} blocks (corrupt or truncated)", a.where, nblocks));
  std::vector<std::uint64_t> csize(static_cast<std::size_t>(nblocks));
  std::uint64_t ctotal = 0;
  for (auto& c : csize) {
    c = src.header(f.header64, swap);
    if (c > src.max_remaining()) throw Failure(fmt::format("{}: compressed block larger than the file", a.where));
    ctotal += c;
  }
  if (ctotal > src.max_remaining())
    throw Failure(fmt::format("{}: {} compressed bytes, but the file has only {} left (truncated?)", a.where, ctotal,
                              src.max_remaining()));
  if (nblocks == 0) return out;
  const std::uint64_t last_size = last == 0 ? block : last;
  const std::uint64_t limit = ctotal * kMaxZlibRatio + 4096;  // no overflow: ctotal <= file size
  // total = (nblocks - 1) * block + last_size must stay <= limit (checked without overflow).
  if (last_size > block || last_size > limit ||
      (nblocks > 1 && (block > limit || nblocks - 1 > (limit - last_size) / std::max<std::uint64_t>(block, 1))))
    throw Failure(fmt::format("{}: compression header claims {} blocks of {} bytes from {} compressed bytes (corrupt)",
                              a.where, nblocks, block, ctotal));
  const std::uint64_t total = (nblocks - 1) * block + last_size;
  out.own.resize(static_cast<std::size_t>(total));
  Bytes comp;
  std::size_t at = 0;
  for (std::uint64_t b = 0; b < nblocks; ++b) {
    const std::uint64_t want = b + 1 == nblocks ? last_size : block;
    src.take(static_cast<std::size_t>(csize[b]), comp);
    uLongf got = static_cast<uLongf>(want);
    const int rc = ::uncompress(out.own.data() + at, &got, comp.data, static_cast<uLong>(comp.size));
    if (rc != Z_OK || got != want)
      throw Failure(fmt::format("{}: zlib block {} of {} is corrupt ({})", a.where, b + 1, nblocks,
                                rc == Z_OK ? "wrong size" : zError(rc)));
    at += static_cast<std::size_t>(want);
  }
  out.adopt();
  return out;
}

// ---- conversion -------------------------------------------------------------

template <class T, class S>
T checked(S s, const ArrayInfo& a, std::size_t i) {
  if constexpr (std::is_floating_point_v<T>) {
    const T v = static_cast<T>(s);
    if (!std::isfinite(v)) throw Failure(fmt::format("{}: value {} is not finite", a.where, i));
    return v;
  } else if constexpr (std::is_integral_v<S>) {
    if (!std::in_range<T>(s)) throw Failure(fmt::format("{}: value {} ({}) is out of range", a.where, i, s));
    return static_cast<T>(s);
  } else {
    // [lower, upper) with upper = 2^digits is exact in double for every T.
    const double d = static_cast<double>(s);
    const double upper = std::ldexp(1.0, std::numeric_limits<T>::digits);
    const double lower = std::is_signed_v<T> ? -upper : 0.0;
    if (!(d == std::floor(d)) || !(d >= lower) || !(d < upper))
      throw Failure(fmt::format("{}: value {} ({}) is not an integer in range", a.where, i, d));
    return static_cast<T>(d);
  }
}

template <class T, class S>
void convert_from(const unsigned char* p, std::size_t n, bool swap, T* out, const ArrayInfo& a) {
  if constexpr (std::is_same_v<S, T>) {
    if (!swap) {
      std::memcpy(out, p, n * sizeof(T));
      if constexpr (std::is_floating_point_v<T>)
        for (std::size_t i = 0; i < n; ++i)
          if (!std::isfinite(out[i])) throw Failure(fmt::format("{}: value {} is not finite", a.where, i));
      return;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    unsigned char b[sizeof(S)];
    std::memcpy(b, p + i * sizeof(S), sizeof(S));
    if (swap) std::reverse(b, b + sizeof(S));
    S s;
    std::memcpy(&s, b, sizeof(S));
    out[i] = checked<T>(s, a, i);
  }
}

template <class T>
void convert(VType t, const unsigned char* p, std::size_t n, bool swap, T* out, const ArrayInfo& a) {
  switch (t) {
    case VType::Int8: return convert_from<T, std::int8_t>(p, n, swap, out, a);
    case VType::UInt8: return convert_from<T, std::uint8_t>(p, n, swap, out, a);
    case VType::Int16: return convert_from<T, std::int16_t>(p, n, swap, out, a);
    case VType::UInt16: return convert_from<T, std::uint16_t>(p, n, swap, out, a);
    case VType::Int32: return convert_from<T, std::int32_t>(p, n, swap, out, a);
    case VType::UInt32: return convert_from<T, std::uint32_t>(p, n, swap, out, a);
    case VType::Int64: return convert_from<T, std::int64_t>(p, n, swap, out, a);
    case VType::UInt64: return convert_from<T, std::uint64_t>(p, n, swap, out, a);
    case VType::Float32: return convert_from<T, float>(p, n, swap, out, a);
    case VType::Float64: return convert_from<T, double>(p, n, swap, out, a);
  }
}

constexpr std::size_t kUnknown = static_cast<std::size_t>(-1);

// Streams the values of an array as T (range-checked) in blocks:
// sink(values, index of the first, count). `expected` values unless kUnknown;
// returns the count. Binary data is converted straight from the file (or the
// decoded buffer), so big arrays need no full-size temporary of their own.
template <class T, class Sink>
std::size_t for_values(const VtuFile& f, const ArrayInfo& a, std::size_t expected, Sink&& sink) {
  constexpr std::size_t kBlock = 1 << 14;
  std::vector<T> buf;
  if (a.format == DataFormat::Ascii) {
    if (!a.has_content) {
      if (expected == 0 || expected == kUnknown) return 0;
      throw Failure(fmt::format("{}: ascii DataArray without data", a.where));
    }
    TextCursor cur(f.text.substr(0, a.content_end), a.content_begin);
    // Each value takes at least two characters (digit and separator).
    const std::size_t room = (a.content_end - a.content_begin) / 2 + 1;
    if (expected != kUnknown && expected > room)
      throw Failure(fmt::format("{}: {} values expected, but the text holds at most {}", a.where, expected, room));
    const bool float_source = a.type == VType::Float32 || a.type == VType::Float64;
    buf.reserve(kBlock);
    std::size_t n = 0;
    while (!cur.at_end()) {
      if (expected != kUnknown && n == expected)
        cur.fail(fmt::format("{}: more than the {} values expected", a.where, expected));
      if constexpr (std::is_floating_point_v<T>) {
        buf.push_back(static_cast<T>(cur.real("a number")));
      } else if (float_source) {
        buf.push_back(checked<T>(cur.real("a number"), a, n));
      } else {
        buf.push_back(checked<T>(cur.integer<std::int64_t>("an integer"), a, n));
      }
      ++n;
      if (buf.size() == kBlock) {
        sink(buf.data(), n - buf.size(), buf.size());
        buf.clear();
      }
    }
    if (!buf.empty()) sink(buf.data(), n - buf.size(), buf.size());
    if (expected != kUnknown && n != expected)
      throw Failure(fmt::format("{}: {} values, expected {}", a.where, n, expected));
    return n;
  }
  const Bytes b = binary_payload(f, a);
  const std::size_t ts = vtype_size(a.type);
  if (b.size % ts != 0)
    throw Failure(fmt::format("{}: {} bytes is not a whole number of {}-byte values", a.where, b.size, ts));
  const std::size_t n = b.size / ts;
  if (expected != kUnknown && n != expected)
    throw Failure(fmt::format("{}: {} values, expected {}", a.where, n, expected));
  buf.resize(std::min(n, kBlock));
  for (std::size_t i = 0; i < n; i += kBlock) {
    const std::size_t m = std::min(kBlock, n - i);
    convert<T>(a.type, b.data + i * ts, m, f.big_endian, buf.data(), a);
    sink(buf.data(), i, m);
  }
  return n;
}

// All values of an array as a vector. Memory is reserved only once the size
// has been checked against the data (the first block arrives).
template <class T>
std::vector<T> read_values(const VtuFile& f, const ArrayInfo& a, std::size_t expected) {
  std::vector<T> out;
  for_values<T>(f, a, expected, [&](const T* v, std::size_t first, std::size_t m) {
    if (first == 0 && expected != kUnknown) out.reserve(expected);
    out.insert(out.end(), v, v + m);
  });
  return out;
}

// Exactly n values into the storage alloc() returns; alloc is called once the
// size has been checked, so an absurd count never allocates.
template <class T, class Alloc>
void read_into(const VtuFile& f, const ArrayInfo& a, std::size_t n, Alloc&& alloc) {
  T* out = nullptr;
  for_values<T>(f, a, n, [&](const T* v, std::size_t first, std::size_t m) {
    if (!out) out = alloc();
    std::memcpy(out + first, v, m * sizeof(T));
  });
}

constexpr std::uint8_t kVtkTriangle = 5, kVtkTetra = 10;

const char* kDefaultLabelArrays[] = {"material", "MaterialIds", "medit:ref", "gmsh:physical",
                                     "CellEntityIds", "Label", "label"};

std::string format_description(const VtuFile& f) {
  if (!f.pieces[0].points) return "vtu";
  const ArrayInfo& a = *f.pieces[0].points;
  std::string s = "vtu ";
  switch (a.format) {
    case DataFormat::Ascii: return s + "ascii";
    case DataFormat::Binary: s += "binary (inline base64)"; break;
    case DataFormat::Appended: s += f.appended_base64 ? "appended base64" : "appended raw"; break;
  }
  if (f.zlib) s += " zlib";
  s += f.header64 ? ", UInt64 header" : ", UInt32 header";
  return s;
}

// Connectivity of nc cells of K points each (offsets already checked) and their
// labels, straight into the mesh arrays.
template <std::size_t K>
void direct_cells(const VtuFile& f, const ArrayInfo& conn, const ArrayInfo* la, std::size_t nc, std::size_t np,
                  std::size_t base, std::vector<std::array<std::int32_t, K>>& cells, std::vector<std::int32_t>& labels) {
  static_assert(sizeof(std::array<std::int32_t, K>) == K * sizeof(std::int32_t));
  const std::size_t old = cells.size();
  std::int32_t* out = nullptr;
  for_values<std::int32_t>(f, conn, nc * K, [&](const std::int32_t* v, std::size_t first, std::size_t m) {
    if (!out) {
      cells.resize(old + nc);
      out = cells[old].data();  // the cells are K packed ints each
    }
    for (std::size_t i = 0; i < m; ++i) {
      if (v[i] < 0 || static_cast<std::size_t>(v[i]) >= np)
        throw Failure(fmt::format("cell {} refers to point {}, but the piece has {} points", (first + i) / K, v[i], np));
      out[first + i] = static_cast<std::int32_t>(base + static_cast<std::size_t>(v[i]));
    }
  });
  if (la) {
    read_into<std::int32_t>(f, *la, nc, [&] {
      labels.resize(old + nc);
      return labels.data() + old;
    });
  } else {
    labels.resize(old + nc, 1);
  }
}

}  // namespace

RawMesh read_vtu(std::string_view text, const MeshReadOptions& options) {
  VtuFile f = Scanner(text).run();
  RawMesh raw;

  // The label array: the requested one, or the first of the defaults in piece 0.
  std::string label_name = options.label_array;
  if (label_name.empty()) {
    for (const char* n : kDefaultLabelArrays) {
      const auto& arrays = f.pieces[0].cell_arrays;
      if (std::any_of(arrays.begin(), arrays.end(), [&](const ArrayInfo& a) { return a.name == n; })) {
        label_name = n;
        break;
      }
    }
  }
  raw.label_source = label_name.empty() ? "none (all cells label 1)" : label_name;

  // A point takes at least 3 bytes in any encoding, a cell at least 2. Each
  // count is checked before it is added, so the sums cannot wrap around.
  const std::uint64_t room = text.size() * (f.zlib ? kMaxZlibRatio : 1);
  std::uint64_t total_points = 0, total_cells = 0;
  for (const auto& piece : f.pieces) {
    check_count(piece.num_points, 3, room - std::min(room, total_points * 3), "NumberOfPoints");
    check_count(piece.num_cells, 2, room - std::min(room, total_cells * 2), "NumberOfCells");
    total_points += piece.num_points;
    total_cells += piece.num_cells;
  }

  for (std::size_t pi = 0; pi < f.pieces.size(); ++pi) {
    const PieceInfo& piece = f.pieces[pi];
    const std::size_t np = static_cast<std::size_t>(piece.num_points);
    const std::size_t nc = static_cast<std::size_t>(piece.num_cells);
    const std::size_t base = raw.points.size();
    if (base + np > static_cast<std::size_t>(INT32_MAX)) throw Failure("more than 2^31 points");
    if (np > 0) {
      if (!piece.points) throw Failure(fmt::format("piece {}: no Points array", pi));
      const ArrayInfo& pa = *piece.points;
      if (pa.components < 1 || pa.components > 3)
        throw Failure(fmt::format("Points: NumberOfComponents is {} (expected 3)", pa.components));
      const auto nd = static_cast<std::size_t>(pa.components);
      if (nd == 3) {  // straight into the points
        read_into<double>(f, pa, np * 3, [&] {
          raw.points.resize(base + np);
          return raw.points[base].data();
        });
      } else {
        const std::vector<double> xyz = read_values<double>(f, pa, np * nd);
        raw.points.resize(base + np, Vec<3>{0, 0, 0});
        for (std::size_t i = 0; i < np; ++i)
          for (std::size_t k = 0; k < nd; ++k) raw.points[base + i][k] = xyz[i * nd + k];
      }
    }
    if (nc == 0) continue;
    if (!piece.connectivity || !piece.offsets || !piece.types)
      throw Failure(fmt::format("piece {}: Cells needs connectivity, offsets and types", pi));
    const ArrayInfo* la = nullptr;
    if (!label_name.empty()) {
      for (const auto& a : piece.cell_arrays)
        if (a.name == label_name) la = &a;
      if (!la) {
        std::string names;
        for (const auto& a : piece.cell_arrays) names += (names.empty() ? "" : ", ") + a.name;
        throw Failure(fmt::format("no cell array \"{}\" in piece {} (cell arrays: {})", excerpt(label_name, 60), pi,
                                  names.empty() ? "none" : excerpt(names, 200)));
      }
      if (la->components != 1)
        throw Failure(fmt::format("{}: NumberOfComponents is {}, a label needs 1", la->where, la->components));
    }
    const std::vector<std::uint8_t> types = read_values<std::uint8_t>(f, *piece.types, nc);
    std::size_t ntet = 0, ntri = 0;
    for (const std::uint8_t t : types) ntet += t == kVtkTetra, ntri += t == kVtkTriangle;

    // The usual piece, all tetrahedra (or all triangles) with offsets k, 2k, ...:
    // connectivity and labels go straight into the mesh, offsets are only checked.
    if (ntet == nc || ntri == nc) {
      const std::int64_t k = ntet == nc ? 4 : 3;
      bool regular = true;
      for_values<std::int64_t>(f, *piece.offsets, nc, [&](const std::int64_t* v, std::size_t first, std::size_t m) {
        for (std::size_t i = 0; i < m && regular; ++i) regular = v[i] == k * static_cast<std::int64_t>(first + i + 1);
      });
      if (regular) {
        if (k == 4) direct_cells(f, *piece.connectivity, la, nc, np, base, raw.tets, raw.tet_labels);
        else direct_cells(f, *piece.connectivity, la, nc, np, base, raw.tris, raw.tri_labels);
        continue;
      }
    }

    const std::vector<std::int64_t> offs = read_values<std::int64_t>(f, *piece.offsets, nc);
    const std::vector<std::int32_t> conn = read_values<std::int32_t>(f, *piece.connectivity, kUnknown);
    std::vector<std::int32_t> labels;
    if (la) labels = read_values<std::int32_t>(f, *la, nc);
    raw.tets.reserve(raw.tets.size() + ntet);
    raw.tet_labels.reserve(raw.tets.size() + ntet);
    raw.tris.reserve(raw.tris.size() + ntri);
    raw.tri_labels.reserve(raw.tris.size() + ntri);
    std::int64_t prev = 0;
    const auto conn_size = static_cast<std::int64_t>(conn.size());
    for (std::size_t c = 0; c < nc; ++c) {
      const std::int64_t end = offs[c];
      if (end < prev || end > conn_size)
        throw Failure(fmt::format("Cells/offsets: cell {} ends at {}, outside [{}, {}] (corrupt)", c, end, prev,
                                  conn_size));
      const std::int64_t n = end - prev;
      const auto* v = conn.data() + prev;
      prev = end;
      const std::uint8_t t = types[c];
      auto vertex = [&](std::int64_t k) {
        const std::int32_t idx = v[k];
        if (idx < 0 || static_cast<std::size_t>(idx) >= np)
          throw Failure(fmt::format("cell {} refers to point {}, but the piece has {} points", c, idx, np));
        return static_cast<std::int32_t>(base + static_cast<std::size_t>(idx));
      };
      const std::int32_t label = labels.empty() ? 1 : labels[c];
      if (t == kVtkTetra || t == kVtkTriangle) {
        const std::int64_t want = t == kVtkTetra ? 4 : 3;
        if (n != want) throw Failure(fmt::format("cell {} of VTK type {} has {} points, not {}", c, t, n, want));
        if (t == kVtkTetra) {
          raw.tets.push_back({vertex(0), vertex(1), vertex(2), vertex(3)});
          raw.tet_labels.push_back(label);
        } else {
          raw.tris.push_back({vertex(0), vertex(1), vertex(2)});
          raw.tri_labels.push_back(label);
        }
      } else {
        ++raw.ignored;
      }
    }
  }
  raw.format = format_description(f);
  return raw;
}

}  // namespace hord::io
