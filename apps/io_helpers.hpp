// Small helpers shared by the subcommands.
#pragma once
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "hord/atomic_file.hpp"
#include "hord/error.hpp"
#include "hord/image_io.hpp"

namespace hord::cli {

// Writes text to `path` atomically.
inline Result<void> write_text(const std::string& path, const std::string& text) {
  return write_atomically(path, [&](const std::string& tmp) -> Result<void> {
    OutFile f(tmp);
    f.print(text);
    f.close();
    return {};
  });
}

inline Result<void> write_json(const std::string& path, const nlohmann::json& j) { return write_text(path, j.dump(2) + "\n"); }

// The one-line warning about a NIfTI file's disagreeing qform and sform, on stderr.
inline void warn_nifti_frame(const ImageReadInfo& info) {
  if (!info.warning.empty()) std::cerr << "hord: warning: " << info.warning << "; choose with --nifti-frame qform|sform\n";
}

}  // namespace hord::cli
