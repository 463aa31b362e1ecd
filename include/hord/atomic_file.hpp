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
//
// The temporary is PATH.tmp-XXXXXXXX. With a non-empty `temp_suffix` it is
// DIR/.STEM.tmp-XXXXXXXX<temp_suffix> instead, STEM being the file name less
// a trailing temp_suffix (compared ignoring case): e.g. "out/Seg.NII.GZ" with
// ".nii.gz" writes "out/.Seg.tmp-1a2b3c4d.nii.gz". For writers that choose the
// format or the compression by the file name, as ITK's do.
Result<void> write_atomically(const std::string& path,
                              const std::function<Result<void>(const std::string& tmp_path)>& write,
                              const std::string& temp_suffix = {});

// Makes SIGINT, SIGTERM and SIGHUP remove the temporaries of the
// write_atomically calls in progress before the process dies of the signal
// (as it would have without the handler: same signal, same exit status), so
// an interrupted command leaves neither a partial file nor a temporary.
// Signals the process ignores stay ignored. Call once, early in main; the
// handler is async-signal-safe (it only unlink()s paths kept in a fixed table).
void remove_temporaries_on_signal();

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
