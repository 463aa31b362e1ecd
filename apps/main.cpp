#include <exception>
#include <iostream>

#include "cli.hpp"
#include "hord/atomic_file.hpp"

namespace hord::cli {
std::vector<Registrar>& registrars() {
  static std::vector<Registrar> r;
  return r;
}
int fail(const std::string& message) {
  std::cerr << "hord: " << message << "\n";
  return kExitBadInput;
}
}  // namespace hord::cli

int main(int argc, char** argv) {
  using namespace hord::cli;
  use_huge_pages(argv);
  // Ctrl-C or a kill during a write leaves no partial output nor temporary.
  hord::remove_temporaries_on_signal();
  CLI::App app{"hord: guaranteed-quality, faithful, homeomorphic meshes of segmented images"};
  app.set_version_flag("--version", "hord 0.1.0");
  app.require_subcommand(1);
  Context ctx;
  for (auto& r : registrars()) r(app, ctx);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  } catch (const std::bad_alloc&) {
    return fail("out of memory");
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  return ctx.result;
}
