#include "hwmodel/object_order/cycle_bound.h"

namespace vpsim::hw {

uint64_t cycle_bound(const HwConfig& config, const FrameSetup& frame) {
  const uint64_t p = uint64_t(config.pipelines);
  const uint64_t ni = uint64_t(frame.pdims[0]), nj = uint64_t(frame.pdims[1]);
  const uint64_t groups = (ni + 2 + p - 1) / p;
  return uint64_t(frame.planes) * ((nj + 2) * groups + 2) + (ni * nj + p - 1) / p + 4 * ni * nj / 8;
}

}  // namespace vpsim::hw
