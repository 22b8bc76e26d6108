// What a pipeline unit did in each cycle, counted: the busy / starved /
// blocked / stalled split that stats.json, the waveforms and the timeline show.
#pragma once

#include <cstdint>
#include <string>

#include "sim/stats.h"

namespace vpsim::hw {

// Why a unit did not work in a cycle: the usual busy / starved / blocked split.
struct Activity {
  uint64_t busy = 0;     // did its work
  uint64_t starved = 0;  // no usable input (or data not yet on chip)
  uint64_t blocked = 0;  // output full
  uint64_t stalled = 0;  // injected random stall
  void register_stats(sim::Stats& s, const std::string& unit) {
    s.add_counter(unit + ".busy", "cycles", "cycles the unit did its work", &busy);
    s.add_counter(unit + ".starved", "cycles", "cycles without usable input", &starved);
    s.add_counter(unit + ".blocked", "cycles", "cycles its output FIFO was full", &blocked);
    s.add_counter(unit + ".stalled", "cycles", "cycles lost to injected random stalls", &stalled);
  }
};

}  // namespace vpsim::hw
