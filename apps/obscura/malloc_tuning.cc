#include "malloc_tuning.h"

#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <cstdlib>
#include <fstream>
#include <set>
#include <string>
#include <string_view>

namespace obscura::cli {
namespace {

constexpr const char* kTunables = "GLIBC_TUNABLES";

// "always [madvise] never": huge pages only for memory that asks for them, which is what
// the tunable makes malloc do. Under "always" malloc gets them anyway; under "never" not at all.
bool kernel_grants_huge_pages_on_request() {
  std::ifstream mode("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  return std::getline(mode, line) && line.find("[madvise]") != std::string::npos;
}

// Whether the command line asks for work on images: a light command, or help anywhere,
// is not worth a second start of the program.
bool touches_images(int argc, char** argv) {
  static const std::set<std::string_view> kLight = {"-h", "--help", "--version", "info", "privacy-frontier"};
  for (int i = 1; i < argc; ++i) {
    if (kLight.count(argv[i]) != 0) return false;
  }
  return argc > 1;
}

}  // namespace

void reexec_with_huge_page_malloc(int argc, char** argv) {
#if defined(__linux__) && defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
  // The user's own tunables (or ours, after the re-execution) are left as they are.
  if (!touches_images(argc, argv) || std::getenv(kTunables) != nullptr || !kernel_grants_huge_pages_on_request()) {
    return;
  }
  if (setenv(kTunables, "glibc.malloc.hugetlb=1", 0) != 0) return;
  execv("/proc/self/exe", argv);
  unsetenv(kTunables);
#else
  (void)argc;
  (void)argv;
#endif
}

void keep_freed_memory_for_reuse() {
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
  // 32 MB is the largest threshold glibc accepts (half its 64 MB arena heaps).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  // Threads' own arenas ignore that threshold: a 64 MB arena heap whose blocks are all
  // free goes back to the kernel, and OpenCV builds its pyramids on its worker threads, so
  // every query faulted them in again (1.5-2.0 million faults in a minute of `serve`; 8,600
  // with one arena, docs/performance.md). One arena for all threads keeps the memory; its
  // lock is taken only for blocks the per-thread caches do not hold. The user's own
  // setting (MALLOC_ARENA_MAX, or arena_max in GLIBC_TUNABLES) is left as it is.
  const char* tunables = std::getenv(kTunables);
  if (std::getenv("MALLOC_ARENA_MAX") == nullptr &&
      (tunables == nullptr || std::string_view(tunables).find("arena_max") == std::string_view::npos)) {
    mallopt(M_ARENA_MAX, 1);
  }
#endif
}

}  // namespace obscura::cli
