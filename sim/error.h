// SimError: the simulated hardware broke one of the kernel's rules (push into a full
// FIFO, pop of an invisible entry, too many SRAM accesses in a cycle, no progress).
// The checks are always on: a model that breaks a timing rule produces cycle counts
// that mean nothing, and the message names the component, the cycle and the numbers.
#pragma once

#include <stdexcept>

namespace vpsim::sim {

struct SimError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace vpsim::sim
