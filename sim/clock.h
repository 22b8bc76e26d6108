// Clock: the current cycle, shared by every component of one model. The model's
// loop evaluates every unit once and then increments `now`; components read it to
// stamp and check their accesses, so no per-cycle commit pass is ever needed.
#pragma once

#include <cstdint>

namespace vpsim::sim {

struct Clock {
  uint64_t now = 0;
};

}  // namespace vpsim::sim
