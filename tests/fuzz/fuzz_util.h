// Shared by the libFuzzer targets and their replay driver.
#pragma once

#include <cstdio>
#include <cstdlib>

// A property the fuzzed code must keep: abort (a finding) when it does not.
#define HF_FUZZ_CHECK(cond, ...)                                                 \
  do {                                                                           \
    if (!(cond)) {                                                               \
      std::fprintf(stderr, "fuzz check failed: %s: ", #cond);                    \
      std::fprintf(stderr, __VA_ARGS__);                                         \
      std::fprintf(stderr, "\n");                                                \
      std::abort();                                                              \
    }                                                                            \
  } while (0)
