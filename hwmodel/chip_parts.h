// The units and links of a chip built for P pipelines, by reference: what
// chip.cpp hands to make_chip_probes() when an observer is attached, so the
// probe registration lives in chip_probes.cpp and not in the clock loop's file.
#pragma once

#include <memory>

#include "hwmodel/chip_probes.h"
#include "hwmodel/compositor.h"
#include "hwmodel/pipelines.h"
#include "hwmodel/slice_memory.h"
#include "hwmodel/voxel_memory/voxel_memory.h"

namespace vpsim::hw {

template <int P, bool C>
struct ChipParts {
  const sim::Clock& clock;
  const HwConfig& config;
  const FrameSetup& frame;
  const std::vector<int>& planes;  // compositing order
  int sections;                    // each renders every plane
  const VoxelMemory& memory;
  const SliceMemory& slices;
  const SliceLoader& loader;
  const Sequencer<P, C>& sequencer;
  const InterpolateI<P, C>& interp_i;
  InterpolateJK<P, C>& interp_jk;  // non-const only for its beam_fifo() accessor
  Gradient<P, C>& gradient;
  const Shader<P, C>& shader;
  Compositor<P>& compositor;
  const sim::Fifo<ColumnGroup<P, C>>& columns;
  const sim::Fifo<ColumnGroup<P, C>>& lerped;
  const sim::Fifo<SampleGroup<P, C>>& samples;
  const sim::Fifo<GradientGroup<P, C>>& gradients;
  const sim::Fifo<ShadedGroup<P>>& shaded;
};

// Instantiated in chip_probes.cpp for every P of kLaneCounts and both C.
template <int P, bool C>
std::unique_ptr<ChipProbes> make_chip_probes(const ChipParts<P, C>& parts);

}  // namespace vpsim::hw
