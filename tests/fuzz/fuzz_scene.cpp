// libFuzzer target for vpsim::fuzz::scene (tests/fuzz/harness.h).
#include "tests/fuzz/harness.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return vpsim::fuzz::run(vpsim::fuzz::scene, data, size);
}
