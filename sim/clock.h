// Clock: the current cycle, shared by every component of one model. The model's
// loop evaluates every unit once and then increments `now`; components read it to
// stamp and check their accesses, so no per-cycle commit pass is ever needed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vpsim::sim {

struct Clock {
  uint64_t now = 0;
  // Every component built on this clock, in construction order: FIFOs, SRAM
  // banks, delay lines and units enter themselves. A model's tests hold its
  // stats and traces against this list, so a component left out of them is
  // loud. Written only while the model is built (hence mutable: components
  // keep a const Clock&).
  struct Part {
    const char* kind;  // "fifo", "sram", "delay", "unit"
    std::string name;
  };
  mutable std::vector<Part> parts;
};

}  // namespace vpsim::sim
