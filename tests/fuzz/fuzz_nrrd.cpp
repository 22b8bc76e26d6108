// libFuzzer target for vpsim::fuzz::nrrd (tests/fuzz/harness.h).
#include "tests/fuzz/harness.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return vpsim::fuzz::run(vpsim::fuzz::nrrd, data, size);
}

// Teem's error paths leak; see kLsanSuppressions.
extern "C" const char* __lsan_default_suppressions() { return vpsim::fuzz::kLsanSuppressions; }
extern "C" const char* __asan_default_options() { return vpsim::fuzz::kAsanOptions; }
