// Streaming base64 decoder for VTK XML data.
//
// VTK encodes an array's header and its data either as one base64 stream or
// as two streams written back to back (the first ending in '=' padding). The
// decoder treats padding as the end of one stream and carries on with the
// next, so both layouts decode to the same bytes. Whitespace is skipped.
#pragma once
#include <array>
#include <cstdint>
#include <string_view>

#include <fmt/format.h>

#include "hord/error.hpp"

namespace hord::io {

class Base64Reader {
 public:
  explicit Base64Reader(std::string_view text, std::size_t pos = 0) : text_(text), pos_(pos) {}

  // Upper bound on the bytes still decodable (for checks before allocating).
  std::size_t max_remaining() const { return (text_.size() - pos_) / 4 * 3 + 3 + (have_ - used_); }
  std::size_t pos() const { return pos_; }

  // Decodes exactly n bytes into out, or throws Failure.
  void read(unsigned char* out, std::size_t n) {
    std::size_t k = 0;
    // Bytes left over from the last quartet.
    while (k < n && used_ < have_) out[k++] = pending_[used_++];
    // Fast path: whole quartets without whitespace or padding.
    while (n - k >= 3 && pos_ + 4 <= text_.size()) {
      const int a = value(text_[pos_]), b = value(text_[pos_ + 1]), c = value(text_[pos_ + 2]),
                d = value(text_[pos_ + 3]);
      if ((a | b | c | d) < 0) break;  // whitespace, padding or garbage: slow path
      const std::uint32_t v = (std::uint32_t(a) << 18) | (std::uint32_t(b) << 12) | (std::uint32_t(c) << 6) |
                              std::uint32_t(d);
      out[k] = static_cast<unsigned char>(v >> 16);
      out[k + 1] = static_cast<unsigned char>(v >> 8);
      out[k + 2] = static_cast<unsigned char>(v);
      k += 3;
      pos_ += 4;
    }
    while (k < n) {
      if (used_ == have_) refill();
      while (k < n && used_ < have_) out[k++] = pending_[used_++];
    }
  }

 private:
  static int value(char ch) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  }
  static bool space(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

  // Decodes one quartet (1..3 bytes) into pending_.
  void refill() {
    std::array<int, 4> q{};
    int got = 0, pad = 0;
    while (got < 4) {
      if (pos_ >= text_.size()) throw Failure("base64 data ends early (truncated or wrong size)");
      const char c = text_[pos_++];
      if (space(c)) continue;
      if (c == '=') {
        if (got < 2) throw Failure(fmt::format("invalid base64 padding at offset {}", pos_ - 1));
        ++pad;
        q[static_cast<std::size_t>(got++)] = 0;
        continue;
      }
      const int v = value(c);
      if (v < 0 || pad > 0) throw Failure(fmt::format("invalid base64 character at offset {}", pos_ - 1));
      q[static_cast<std::size_t>(got++)] = v;
    }
    const std::uint32_t v = (std::uint32_t(q[0]) << 18) | (std::uint32_t(q[1]) << 12) |
                            (std::uint32_t(q[2]) << 6) | std::uint32_t(q[3]);
    pending_[0] = static_cast<unsigned char>(v >> 16);
    pending_[1] = static_cast<unsigned char>(v >> 8);
    pending_[2] = static_cast<unsigned char>(v);
    have_ = static_cast<std::size_t>(3 - pad);
    used_ = 0;
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  std::array<unsigned char, 3> pending_{};
  std::size_t have_ = 0, used_ = 0;
};

}  // namespace hord::io
