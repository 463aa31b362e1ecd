// Files that appear whole or not at all: write to PATH.tmp-XXXX, then rename.
#pragma once
#include <cstdio>
#include <functional>
#include <string>

#include "hord/error.hpp"

namespace hord {

// Calls write(tmp_path) and, if it succeeds, renames tmp_path to path. On any
// failure (error returned or exception thrown) the temporary is removed and
// `path` is left untouched.
Result<void> write_atomically(const std::string& path,
                              const std::function<Result<void>(const std::string& tmp_path)>& write);

// Binary output stream with error checking, for writers.
class OutFile {
 public:
  explicit OutFile(const std::string& path);  // throws Failure if it cannot open
  ~OutFile();
  OutFile(const OutFile&) = delete;
  OutFile& operator=(const OutFile&) = delete;
  void write(const void* data, std::size_t bytes);
  void print(const std::string& text) { write(text.data(), text.size()); }
  void close();  // throws Failure on a failed flush (disk full, ...)

 private:
  std::FILE* f_ = nullptr;
  std::string path_;
};

}  // namespace hord
