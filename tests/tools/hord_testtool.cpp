#include <exception>
#include <iostream>

#include "testtool.hpp"

namespace hord::testtool {
std::vector<Registrar>& registrars() {
  static std::vector<Registrar> r;
  return r;
}
}  // namespace hord::testtool

int main(int argc, char** argv) {
  CLI::App app{"hord_testtool: test and measurement helpers (not installed)"};
  app.require_subcommand(1);
  for (auto& r : hord::testtool::registrars()) r(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "hord_testtool: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
