// The frame's cycles in closed form (docs/hwmodel.md, "Cycles"): what the
// pipelines need with ideal memory and no sectioning. The model's count comes
// from its dataflow; this is the yardstick it is tested against (within 5 %)
// and what trace writers use to estimate a whole frame's size before the run.
#pragma once

#include <cstdint>

#include "golden/frame/frame.h"
#include "hwmodel/hw_config.h"

namespace vpsim::hw {

// planes · ((Nj + 2) · G + 2) + ⌈Ni · Nj / P⌉ + 4 · Ni · Nj / 8, G = ⌈(Ni + 2) / P⌉:
// the groups the sequencer issues per plane with its halo beams and columns,
// two cycles per plane in the gradient stage, the compositor's finish of the
// rays in its buffer, and the first slices' load at one burst of 8 voxels per
// cycle. Sectioning adds each strip's halo on top (docs/validation.md).
uint64_t cycle_bound(const HwConfig& config, const FrameSetup& frame);

}  // namespace vpsim::hw
