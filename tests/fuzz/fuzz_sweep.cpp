// libFuzzer target for vpsim::fuzz::sweep_file (tests/fuzz/harness_sweep.h).
#include "tests/fuzz/harness_sweep.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return vpsim::fuzz::run(vpsim::fuzz::sweep_file, data, size);
}
