// HwConfig: the parameters of the modelled chip. Values not firmly sourced
// (docs/sources.md) are parameters with documented defaults.
#pragma once

#include <cstdint>
#include <string>

#include "golden/arith/number_format.h"
#include "hwmodel/voxel_memory/sdram_config.h"

namespace vpsim::hw {

struct HwConfig {
  // The machine that runs (hwmodel/machine.h): "object-order", VolumePro-style.
  std::string architecture = "object-order";
  int pipelines = 4;             // [R] VP500: 4 pipelines x 1 sample per clock
  SdramConfig memory;            // voxel memory; memory.pipeline_clock_mhz is the chip clock
  int slice_slots = 0;           // voxel slices held on chip; 0 = the minimum the layout needs
  int section_width = 0;         // output columns per section (docs/hwmodel.md "Sectioning"); 0 = none [?]
  int section_memory_bits = 64;  // off-chip section memory: bits moved per cycle [?]
  uint64_t section_memory_states = 0;  // its capacity in ray states; 0 = what the frame needs [?]
  int link_fifo_depth = 4;       // groups between consecutive stages
  // Pipeline depth of each stage, cycles (what enters in cycle t leaves in t + latency) [?]
  int interpolation_latency = 2, gradient_latency = 2, shading_latency = 4, compositing_latency = 2;
  uint64_t watchdog_cycles = 200000;  // cycles without progress before the run stops
  double stall_rate = 0;              // seeded random stalls at FIFOs and memory responses
  uint64_t seed = 1;
  arith::Formats formats;             // the datapath's number formats; binary32 by default

  double clock_mhz() const { return memory.pipeline_clock_mhz; }
  void validate() const;  // ConfigError naming the key
  // The smallest watchdog_cycles validate() accepts: the longest a run can
  // go without progress that is not a deadlock (a burst read through two
  // refreshes and a row conflict at these timings and clocks, plus a run
  // of random stalls that stall_rate makes practically impossible). Needs
  // a valid memory config and stall_rate.
  uint64_t min_watchdog_cycles() const;
};

}  // namespace vpsim::hw

#include <string>
#include <vector>

namespace vpsim::hw {

// A config from TOML text, then "key=value" overrides ("memory.t_cl=4");
// unknown keys, wrong types and bad values are ConfigErrors naming the key.
HwConfig parse_hw_config(const std::string& text, const std::string& origin,
                         const std::vector<std::string>& overrides = {});
// A preset name (hwmodel/presets/NAME.toml) or a TOML file path.
HwConfig load_hw_config(const std::string& preset_or_file, const std::vector<std::string>& overrides = {});
// Every key with its value; parse_hw_config of it gives the same config.
std::string hw_config_to_toml(const HwConfig& config);

}  // namespace vpsim::hw
