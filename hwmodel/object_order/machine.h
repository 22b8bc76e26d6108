// The object-order machine (VolumePro-style): voxel slices stream through P
// pipelines of interpolation, gradient, shading and compositing in lockstep,
// sample plane after sample plane of the sheared volume (docs/hwmodel.md).
#pragma once

#include "hwmodel/machine.h"

namespace vpsim::hw {

const Machine& object_order_machine();

}  // namespace vpsim::hw
