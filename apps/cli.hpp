// The hord command line: one file per subcommand, each registering itself.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace hord::cli {

// Exit codes: 0 success, 1 a checked bound or invariant failed, 2 bad input or usage.
inline constexpr int kExitOk = 0;
inline constexpr int kExitCheckFailed = 1;
inline constexpr int kExitBadInput = 2;

// A subcommand sets `result` (exit code) from its callback.
struct Context {
  int result = kExitOk;
};

using Registrar = std::function<void(CLI::App& app, Context& ctx)>;
std::vector<Registrar>& registrars();
struct Register {
  explicit Register(Registrar r) { registrars().push_back(std::move(r)); }
};

// Prints "hord: <message>" on stderr and returns kExitBadInput.
int fail(const std::string& message);

// Re-executes the process once with glibc's malloc on transparent huge pages
// (huge_pages.cpp); returns when that is off, already done, or impossible.
void use_huge_pages(char** argv);

}  // namespace hord::cli
