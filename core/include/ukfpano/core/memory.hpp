#pragma once
/// Handing freed heap memory back to the system between the passes of a job.
#include <cstddef>  // defines __GLIBC__ where the C library is glibc
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace ukfpano {

/// Returns the heap's free pages to the system. glibc keeps the pages of small blocks that a
/// pass freed (a frame digest's grids, an estimate's pairs) resident, so the next pass's peak
/// would count them again (docs/benchmarks.md, "The default render estimates the exposure
/// first"). A no-op where the C library is not glibc.
inline void releaseFreedMemory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

}  // namespace ukfpano
