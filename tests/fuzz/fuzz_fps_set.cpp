// libFuzzer target for vpsim::fuzz::fps_set (tests/fuzz/harness_fps_set.h).
#include "tests/fuzz/harness_fps_set.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return vpsim::fuzz::run(vpsim::fuzz::fps_set, data, size);
}
