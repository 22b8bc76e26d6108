// libFuzzer target for vpsim::fuzz::hw_config (tests/fuzz/harness_hw.h).
#include "tests/fuzz/harness_hw.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return vpsim::fuzz::run(vpsim::fuzz::hw_config, data, size);
}
