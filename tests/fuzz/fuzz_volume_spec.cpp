// libFuzzer target for vpsim::fuzz::volume_spec (tests/fuzz/harness.h).
#include "tests/fuzz/harness.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return vpsim::fuzz::run(vpsim::fuzz::volume_spec, data, size);
}
