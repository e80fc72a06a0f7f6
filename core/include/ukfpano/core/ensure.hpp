#pragma once
/// Contract checks: a violated precondition is a programming error, so it aborts with the
/// file and line instead of returning. Numerical failures are returned (result.hpp), I/O
/// errors are thrown (io::InputError); CONTRIBUTING.md has the whole policy.
#include <cstdio>
#include <cstdlib>

#define UKFPANO_ENSURE(cond)                                                             \
  do {                                                                                   \
    if (!(cond)) {                                                                       \
      std::fprintf(stderr, "%s:%d: contract violated: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                      \
    }                                                                                    \
  } while (false)
