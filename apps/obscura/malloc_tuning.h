#pragma once

namespace obscura::cli {

// How this process's malloc serves the few hundred MB of fresh memory a query touches
// (OpenCV's SIFT pyramid of a 1536x1024 photo at twice its size is about 370 MB). With
// glibc's defaults that memory goes back to the kernel after every query and is faulted in
// again, 4 KiB at a time, by the next; on the 2-core virtual machine the faults cost more
// than the extraction itself (docs/performance.md, "Memory faults").

// Re-executes this program once with glibc's malloc asking for transparent huge pages
// (GLIBC_TUNABLES=glibc.malloc.hugetlb=1), where the kernel grants them on request and the
// user has not set GLIBC_TUNABLES; returns (and the program goes on as it is) otherwise or
// when the re-execution fails. glibc reads its tunables only when a program starts. The
// second start costs about 0.17 s (the shared libraries are loaded again), so commands that
// touch no images (help, version, `map info`, `privacy-frontier`) are not re-executed.
void reexec_with_huge_page_malloc(int argc, char** argv);

// Keeps freed memory in the process for the next query: no block up to 32 MB (a pyramid
// level) gets its own mapping, free memory is not handed back to the kernel, and all
// threads allocate from one arena (whose free memory is kept; other arenas' is not).
void keep_freed_memory_for_reuse();

}  // namespace obscura::cli
