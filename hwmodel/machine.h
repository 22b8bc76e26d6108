// A machine: one architecture of volume-rendering hardware, built for a frame
// and clocked until the base plane is done. Commands, checks, stats and trace
// writers talk to every machine through this interface, ChipResult
// (hwmodel/chip.h) and ChipProbes (hwmodel/chip_probes.h) only;
// HwConfig::architecture names the one that runs. A new architecture is a
// folder of units beside object_order/ and one line in machine.cpp.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "golden/frame/frame.h"
#include "golden/volumes/volume.h"
#include "hwmodel/chip.h"
#include "hwmodel/hw_config.h"

namespace vpsim::hw {

class Machine {
 public:
  virtual ~Machine() = default;
  virtual std::string_view name() const = 0;         // its HwConfig::architecture
  virtual std::string_view description() const = 0;  // one line, for listings and errors
  // The frame on this machine: as hw::simulate (hwmodel/chip.h), whose checks
  // of the config and the frame have already passed.
  virtual ChipResult run(const HwConfig& config, const FrameSetup& frame, const Volume& volume,
                         const std::function<void(double)>& progress, ChipObserver* observer) const = 0;
  // The frame's cycles in closed form: a lower bound (ideal memory), the
  // yardstick of docs/hwmodel.md and traces' size estimates.
  virtual uint64_t cycle_bound(const HwConfig& config, const FrameSetup& frame) const = 0;
};

// The machine of that architecture, or null.
const Machine* find_machine(std::string_view architecture);
// "object-order (VolumePro-style ...)": every machine, for errors and --help.
std::string machine_list();

}  // namespace vpsim::hw
