// Transparent huge pages for the CLI's large arrays. glibc reads its malloc
// tunables once, when the process starts, so the CLI re-executes itself once
// with glibc.malloc.hugetlb=1 added to GLIBC_TUNABLES (malloc then asks the
// kernel for huge pages, madvise(MADV_HUGEPAGE), on its large chunks and
// heaps). The octree, the fill and the decimation touch hundreds of MB at
// random: on aal at H = 2 this cut the run from 37.0 to 31.3 s (refinement
// 14.3 -> 11.5 s) for 10 to 30 MB more peak memory. Off when the kernel's
// transparent huge pages are "never", when the tunable is already set (by the
// user, or by the first run), or with HORD_HUGE_PAGES=0.
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "cli.hpp"

namespace hord::cli {

void use_huge_pages(char** argv) {
  const char* off = std::getenv("HORD_HUGE_PAGES");
  if (off && std::string(off) == "0") return;
  const char* current = std::getenv("GLIBC_TUNABLES");
  std::string tunables = current ? current : "";
  if (tunables.find("glibc.malloc.hugetlb") != std::string::npos) return;
  std::ifstream thp("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string mode;
  if (!std::getline(thp, mode) || mode.find("[never]") != std::string::npos) return;
  tunables = tunables.empty() ? "glibc.malloc.hugetlb=1" : tunables + ":glibc.malloc.hugetlb=1";
  if (setenv("GLIBC_TUNABLES", tunables.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  // The exec failed: go on in this process, without huge pages.
}

}  // namespace hord::cli
