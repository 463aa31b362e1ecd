// Small helpers shared by the subcommands.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

#include "hord/atomic_file.hpp"
#include "hord/error.hpp"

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

}  // namespace hord::cli
