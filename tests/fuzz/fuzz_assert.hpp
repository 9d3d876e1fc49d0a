#pragma once
// The fuzz targets' checks: a broken promise prints the condition and its line, then aborts, so
// libFuzzer keeps the input as a crash and the log says which promise it broke.
#include <cstdio>
#include <cstdlib>

#define FUZZ_ASSERT(cond)                                                                  \
  do {                                                                                     \
    if (!(cond)) {                                                                         \
      std::fprintf(stderr, "FUZZ_ASSERT failed at %s:%d: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                        \
    }                                                                                      \
  } while (0)
