// Internal helpers for the mesh readers and writers: a read-only mapped file,
// a token cursor for ASCII formats, a byte cursor for binary ones, and a
// buffered text writer. Errors are thrown as Failure (caught at the public
// entry point, which prefixes the path), always as a single line.
#pragma once
#include <fmt/compile.h>
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>

#include "hord/atomic_file.hpp"
#include "hord/error.hpp"

namespace hord::io {

// The whole file, memory-mapped (read-only), so big binary arrays are
// converted straight from the page cache without an intermediate copy.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path);  // throws Failure
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::string_view view() const { return {data_, size_}; }
  std::size_t size() const { return size_; }

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  bool mapped_ = false;
  std::string fallback_;  // when mmap is not possible
};

// Printable, bounded excerpt of file content for error messages (keeps the
// message on one line even for binary garbage).
inline std::string excerpt(std::string_view s, std::size_t max = 24) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < max; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (s.size() > max) out += "...";
  return out;
}

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

// Whitespace-separated tokens over a text. `hash_comments` makes '#' start a
// comment running to the end of the line (Medit).
class TextCursor {
 public:
  TextCursor(std::string_view text, std::size_t pos = 0, bool hash_comments = false)
      : text_(text), pos_(pos), hash_comments_(hash_comments) {}

  std::size_t pos() const { return pos_; }
  void seek(std::size_t p) { pos_ = p; }
  std::string_view text() const { return text_; }
  std::size_t remaining() const { return text_.size() - pos_; }

  void skip_space() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (is_space(c)) {
        ++pos_;
      } else if (hash_comments_ && c == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }
  bool at_end() {
    skip_space();
    return pos_ >= text_.size();
  }
  // Next token, empty at the end of the text.
  std::string_view token() {
    skip_space();
    const std::size_t b = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_]) && !(hash_comments_ && text_[pos_] == '#')) ++pos_;
    return text_.substr(b, pos_ - b);
  }
  std::string_view peek() {
    const std::size_t save = pos_;
    const std::string_view t = token();
    pos_ = save;
    return t;
  }
  // Consumes the rest of the current line, including its '\n'.
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    if (pos_ < text_.size()) ++pos_;
  }

  // Integer token; rejects trailing garbage ("12x") and values outside T.
  template <class T>
  T integer(const char* what) {
    static_assert(std::is_integral_v<T>);
    skip_space();
    const char* b = text_.data() + pos_;
    const char* e = text_.data() + text_.size();
    if (b == e) fail(fmt::format("unexpected end of file, expected {}", what));
    if (*b == '+') ++b;
    T v{};
    const auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || (r.ptr != e && !is_space(*r.ptr) && !(hash_comments_ && *r.ptr == '#'))) {
      const std::string_view t = token_at(pos_);
      if (r.ec == std::errc::result_out_of_range)
        fail(fmt::format("{} out of range: \"{}\"", what, excerpt(t)));
      fail(fmt::format("expected {}, got \"{}\"", what, excerpt(t)));
    }
    pos_ = static_cast<std::size_t>(r.ptr - text_.data());
    return v;
  }

  double real(const char* what) {
    skip_space();
    const char* b = text_.data() + pos_;
    const char* e = text_.data() + text_.size();
    if (b == e) fail(fmt::format("unexpected end of file, expected {}", what));
    if (*b == '+') ++b;
    double v = 0;
    const auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || (r.ptr != e && !is_space(*r.ptr) && !(hash_comments_ && *r.ptr == '#')) ||
        !std::isfinite(v)) {
      const std::string_view t = token_at(pos_);
      if (r.ec == std::errc() && !std::isfinite(v)) fail(fmt::format("non-finite {} \"{}\"", what, excerpt(t)));
      if (r.ec == std::errc::result_out_of_range) fail(fmt::format("{} out of range: \"{}\"", what, excerpt(t)));
      fail(fmt::format("expected {}, got \"{}\"", what, excerpt(t)));
    }
    pos_ = static_cast<std::size_t>(r.ptr - text_.data());
    return v;
  }

  // Consumes `word` (exact) or fails.
  void expect(std::string_view word) {
    const std::size_t at = pos_;
    const std::string_view t = token();
    if (t != word) {
      pos_ = at;
      skip_space();
      if (t.empty()) fail(fmt::format("unexpected end of file, expected {}", word));
      fail(fmt::format("expected {}, got \"{}\"", word, excerpt(t)));
    }
  }

  // 1-based line of a position (computed only when reporting an error).
  std::size_t line_of(std::size_t p) const {
    std::size_t line = 1;
    const std::size_t n = p < text_.size() ? p : text_.size();
    for (std::size_t i = 0; i < n; ++i) line += text_[i] == '\n';
    return line;
  }
  [[noreturn]] void fail(const std::string& message) const {
    throw Failure(fmt::format("line {}: {}", line_of(pos_), message));
  }

 private:
  std::string_view token_at(std::size_t p) const {
    std::size_t e = p;
    while (e < text_.size() && !is_space(text_[e])) ++e;
    return text_.substr(p, e - p);
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  bool hash_comments_ = false;
};

// Little-endian binary values at a position in the file, bounds-checked.
class ByteCursor {
 public:
  explicit ByteCursor(std::string_view data, std::size_t pos = 0) : data_(data), pos_(pos) {}
  std::size_t pos() const { return pos_; }
  void seek(std::size_t p) { pos_ = p; }
  std::size_t remaining() const { return pos_ <= data_.size() ? data_.size() - pos_ : 0; }
  const char* ptr() const { return data_.data() + pos_; }

  void need(std::size_t bytes, const char* what) const {
    if (bytes > remaining())
      throw Failure(fmt::format("truncated file: {} needs {} bytes at offset {}, only {} left", what, bytes, pos_,
                                remaining()));
  }
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  void skip(std::size_t bytes, const char* what) {
    need(bytes, what);
    pos_ += bytes;
  }

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
};

// n * per_item bytes, refusing counts that cannot fit in `available` bytes (so
// an absurd header count fails before anything is allocated).
inline void check_count(std::uint64_t n, std::uint64_t min_bytes_per_item, std::uint64_t available,
                        const char* what) {
  if (min_bytes_per_item && n > available / min_bytes_per_item)
    throw Failure(fmt::format("{} count {} cannot fit in the {} bytes left in the file", what, n, available));
}

// Buffered output for text and binary records: lines are formatted with fmt
// (binary values appended with put) into one buffer that is flushed to the
// file in large blocks.
class BufferedOut {
 public:
  explicit BufferedOut(OutFile& file) : file_(file) {}
  BufferedOut(const BufferedOut&) = delete;
  BufferedOut& operator=(const BufferedOut&) = delete;

  auto out() { return std::back_inserter(buf_); }
  // Call after each record or so; flushes once the buffer is large.
  void maybe_flush() {
    if (buf_.size() >= kFlushBytes) flush();
  }
  void flush() {
    file_.write(buf_.data(), buf_.size());
    buf_.clear();
  }
  void print(std::string_view s) {
    buf_.append(s.data(), s.data() + s.size());
    maybe_flush();
  }
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const char* p = reinterpret_cast<const char*>(&v);
    buf_.append(p, p + sizeof(T));
  }

 private:
  static constexpr std::size_t kFlushBytes = std::size_t(1) << 20;
  OutFile& file_;
  fmt::memory_buffer buf_;
};

}  // namespace hord::io
