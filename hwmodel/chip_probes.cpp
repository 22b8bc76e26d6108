#include "hwmodel/chip_probes.h"

#include "golden/input/errors.h"

namespace vpsim::hw {

const CounterTrace& ChipProbes::counter(const std::string& name) const {
  for (const CounterTrace& c : counters)
    if (c.name == name) return c;
  VPSIM_CHECK(!"a counter of ChipProbes::counters");
  return counters.front();
}

}  // namespace vpsim::hw
