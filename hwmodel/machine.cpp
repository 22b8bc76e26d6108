#include "hwmodel/machine.h"

#include <array>

#include "hwmodel/object_order/machine.h"

namespace vpsim::hw {

namespace {

// Every machine vpsim models, by architecture name.
std::array<const Machine*, 1> machines() { return {&object_order_machine()}; }

}  // namespace

const Machine* find_machine(std::string_view architecture) {
  for (const Machine* m : machines())
    if (m->name() == architecture) return m;
  return nullptr;
}

std::string machine_list() {
  std::string out;
  for (const Machine* m : machines())
    out.append(out.empty() ? "" : ", ").append(m->name()).append(" (").append(m->description()).append(")");
  return out;
}

}  // namespace vpsim::hw
