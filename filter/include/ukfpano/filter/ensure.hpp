#pragma once
/// Contract checks: a violated precondition is a programming error, so it aborts with the
/// file and line instead of returning. Numerical failures are returned (std::optional), and
/// I/O errors are thrown (ukfpano::io::InputError); see DEVELOPERS.md.
#include <cstdio>
#include <cstdlib>

#define UKFPANO_ENSURE(cond)                                                             \
  do {                                                                                   \
    if (!(cond)) {                                                                       \
      std::fprintf(stderr, "%s:%d: contract violated: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                      \
    }                                                                                    \
  } while (false)
