// Helpers every pipeline stage uses: per-unit activity counters and each
// stage's copy of the plane registers.
#pragma once

#include <cstdint>
#include <string>

#include "golden/frame/frame.h"
#include "sim/fifo.h"
#include "sim/registry.h"
#include "sim/stall.h"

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

// A stage's plane registers (the ray template of the group's plane), loaded
// when the first group of a new plane reaches the stage.
class PlaneRegisters {
 public:
  const PlaneGeometry& of(const FrameSetup& f, int plane) {
    if (plane != plane_) {
      geometry_ = plane_geometry(f, plane);
      plane_ = plane;
    }
    return geometry_;
  }

 private:
  int plane_ = -1;
  PlaneGeometry geometry_;
};

}  // namespace vpsim::hw
