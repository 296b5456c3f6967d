#pragma once
// Shared by the fuzz targets: what a parse that did not throw must satisfy. Anything else
// than InputError escaping a parser, or a broken invariant, aborts so libFuzzer reports it.
#include <cstdio>
#include <cstdlib>

#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"

#define FT_FUZZ_REQUIRE(cond)                                                       \
  do {                                                                              \
    if (!(cond)) {                                                                  \
      std::fprintf(stderr, "fuzz invariant failed: %s (%s:%d)\n", #cond, __FILE__, __LINE__); \
      std::abort();                                                                 \
    }                                                                               \
  } while (0)

// Runs `f`; an InputError is the expected outcome for bad input, and its message must say
// something. A valid result must pass the validator (which throws InputError itself).
template <typename F>
void fuzz_guard(F&& f) {
  try {
    f();
  } catch (const fingertrack::core::InputError& e) {
    FT_FUZZ_REQUIRE(e.what()[0] != '\0');
  }
}

// libFuzzer's start-up hook: the readers' warnings would flood the log and slow the run.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  fingertrack::core::set_log_level(fingertrack::core::LogLevel::kQuiet);
  return 0;
}
