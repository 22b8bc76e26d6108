#include "sim/watchdog.h"

#include <string>

#include "sim/error.h"
#include "sim/registry.h"

namespace vpsim::sim {

Watchdog::Watchdog(const Clock& clock, uint64_t limit, const Registry* registry)
    : clock_(&clock), limit_(limit), registry_(registry), last_progress_(clock.now) {
  if (limit == 0) throw SimError("watchdog: limit must be at least 1 cycle");
}

void Watchdog::fire() const {
  std::string msg = "watchdog: no progress for " + std::to_string(clock_->now - last_progress_) +
                    " cycles at cycle " + std::to_string(clock_->now) + " (limit " + std::to_string(limit_) +
                    ", last progress at cycle " + std::to_string(last_progress_) + ")";
  if (registry_) msg += "\n" + registry_->dump();
  throw SimError(msg);
}

}  // namespace vpsim::sim
