// Sectioning: the sample grid of every plane cut into strips of `width`
// output columns (docs/hwmodel.md "Sectioning"). All planes of one section are
// processed before the next, so the slice memories hold one section's columns
// instead of a whole slice's. A section computes its output columns plus one
// halo column on each side (the gradient's i-neighbours) from the voxels of
// those columns and one more (the lerp's i+1): edge voxels of neighbouring
// sections are read again from the voxel memory.
#pragma once

#include <vector>

#include "golden/frame/frame.h"

namespace vpsim::hw {

struct Section {
  int col0 = -1;    // sample-grid column of lane 0 of group 0
  int groups = 0;   // groups of P columns per beam
  int out_lo = 0;   // output columns [out_lo, out_hi): the samples this section composites
  int out_hi = 0;
  int columns(int pipelines) const { return groups * pipelines; }
};

// The sections in processing order. width 0 (or >= Ni): one section of every
// column -1 .. Ni, as without sectioning. Otherwise strips ordered along the
// rays' drift in i over `plane_order`, so every ray meets its sections, and
// so its samples, in compositing order.
std::vector<Section> make_sections(const FrameSetup& frame, int width, int pipelines,
                                   const std::vector<int>& plane_order);

}  // namespace vpsim::hw
