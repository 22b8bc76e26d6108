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

template <int P>
struct ChipParts {
  const sim::Clock& clock;
  const HwConfig& config;
  const FrameSetup& frame;
  const std::vector<int>& planes;  // compositing order
  int sections;                    // each renders every plane
  const VoxelMemory& memory;
  const SliceMemory& slices;
  const SliceLoader& loader;
  const Sequencer<P>& sequencer;
  const InterpolateI<P>& interp_i;
  InterpolateJK<P>& interp_jk;  // non-const only for its beam_fifo() accessor
  Gradient<P>& gradient;
  const Shader<P>& shader;
  Compositor<P>& compositor;
  const sim::Fifo<ColumnGroup<P>>& columns;
  const sim::Fifo<ColumnGroup<P>>& lerped;
  const sim::Fifo<SampleGroup<P>>& samples;
  const sim::Fifo<GradientGroup<P>>& gradients;
  const sim::Fifo<ShadedGroup<P>>& shaded;
};

// Instantiated in chip_probes.cpp for every P of kLaneCounts.
template <int P>
std::unique_ptr<ChipProbes> make_chip_probes(const ChipParts<P>& parts);

}  // namespace vpsim::hw
