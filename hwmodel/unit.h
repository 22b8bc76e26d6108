// A unit of a machine, and what the machine asks of every unit once, before
// cycle 0: its stats, its traces, its progress for the watchdog, its stall
// point. Its tick stays its own: typed by its links, called in the machine's
// tick order. A unit names everything it registers from its own name and from
// its FIFOs' and SRAMs' names, so no other file types them again.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "sim/clock.h"
#include "sim/registry.h"

namespace vpsim::hw {

class ProbeBuilder;  // hwmodel/probe_builder.h

class Unit {
 public:
  // Enters the clock's census (sim/clock.h), like every FIFO and SRAM.
  Unit(const sim::Clock& clock, std::string name) : name_(std::move(name)) { clock.parts.push_back({"unit", name_}); }
  virtual ~Unit() = default;
  Unit(const Unit&) = delete;
  Unit& operator=(const Unit&) = delete;

  const std::string& name() const { return name_; }
  // Its counters into Stats, its FIFOs and SRAMs (with theirs), its state for the watchdog's dump.
  virtual void register_stats(sim::Registry& registry) = 0;
  // What traces see of it (hwmodel/probe_builder.h); built only when a trace is on.
  virtual void register_probes(ProbeBuilder& probes) const = 0;
  // Counters that grow whenever it makes progress: the watchdog's view of it.
  virtual void progress_counters(std::vector<const uint64_t*>& out) const { (void)out; }
  // Seeded random stalls: timing only. False: the unit has no stall point.
  virtual bool inject_stalls(uint64_t seed, double rate) {
    (void)seed, (void)rate;
    return false;
  }

 private:
  std::string name_;
};

}  // namespace vpsim::hw
