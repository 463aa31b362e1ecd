// hord_testtool: subcommands register themselves here (one file per subcommand).
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace hord::testtool {
// Each registrar adds one subcommand to the app; returns nothing, sets callbacks.
using Registrar = std::function<void(CLI::App&)>;
std::vector<Registrar>& registrars();
struct Register {
  explicit Register(Registrar r) { registrars().push_back(std::move(r)); }
};
}  // namespace hord::testtool
