#include "hwmodel/chip.h"

#include <chrono>

#include "golden/input/errors.h"
#include "hwmodel/machine.h"

namespace vpsim::hw {

ChipResult simulate(const HwConfig& config, const FrameSetup& frame, const Volume& volume,
                    const std::function<void(double)>& progress, ChipObserver* observer) {
  const auto start = std::chrono::steady_clock::now();
  config.validate();
  const Machine* machine = find_machine(config.architecture);
  VPSIM_CHECK(machine != nullptr);  // validate() checked the name
  ChipResult r = machine->run(config, frame, volume, progress, observer);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace vpsim::hw
