// Helpers every pipeline stage uses: stamped inter-stage FIFOs (an entry is
// usable once its stage latency has passed) and per-unit activity counters.
#pragma once

#include <cstdint>
#include <string>

#include "sim/fifo.h"
#include "sim/registry.h"
#include "sim/stall.h"

namespace vpsim::hw {

template <class G>
bool usable(const sim::Fifo<G>& f, uint64_t now) {
  return f.can_pop() && f.front().pos.ready <= now;
}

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
