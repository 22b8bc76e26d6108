// A hardware run: the machine HwConfig::architecture names (hwmodel/machine.h)
// built from the driver's frame set-up (the host interface) and the volume,
// which goes into the modelled voxel memory and nowhere else, and clocked
// until its base plane is done.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "golden/frame/frame.h"
#include "golden/frame/image.h"
#include "golden/volumes/volume.h"
#include "hwmodel/hw_config.h"
#include "sim/clock.h"
#include "sim/stats.h"

namespace vpsim::hw {

class ChipObserver;  // hwmodel/chip_probes.h: traces

struct ChipResult {
  Image base_plane;
  uint64_t cycles = 0;
  uint64_t samples = 0;        // samples inside the volume that reached the compositor
  double wall_s = 0;           // host time of the simulation
  std::vector<sim::Stats::Entry> stats;
  uint64_t sram_bits = 0;      // on-chip storage modelled: the registry's counted FIFOs and SRAMs
  std::vector<sim::Clock::Part> parts;  // every component built (sim/clock.h): what tests hold stats against
};

// Throws ConfigError for a configuration the model cannot run (naming the key),
// InputError for scene options the hardware does not support, and
// sim::SimError for a broken invariant during the run (overflow, deadlock).
// `progress`, if given, is called about every million cycles with the
// fraction of sample planes read so far. `observer`, if given, sees every
// cycle (traces, hwmodel/chip_probes.h); it changes no cycle and no bit.
// The config's number formats are the frame's, and hold this volume's samples
// and gradients (ConfigError naming the key otherwise). simulate() calls it.
void check_formats(const HwConfig& config, const FrameSetup& frame, const Volume& volume);

ChipResult simulate(const HwConfig& config, const FrameSetup& frame, const Volume& volume,
                    const std::function<void(double)>& progress = {}, ChipObserver* observer = nullptr);

}  // namespace vpsim::hw
