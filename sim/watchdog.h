// Watchdog: a model that deadlocks must stop with a reason, not spin forever. The
// model calls progress() whenever work retires and check() once per cycle (or every
// few cycles); more than `limit` cycles without progress throws SimError with the
// Registry's dump, which shows the full FIFO and the unit waiting on it.
#pragma once

#include <cstdint>

#include "sim/clock.h"

namespace vpsim::sim {

class Registry;

class Watchdog {
 public:
  Watchdog(const Clock& clock, uint64_t limit, const Registry* registry = nullptr);

  void progress() { last_progress_ = clock_->now; }
  void check() const {
    if (clock_->now - last_progress_ > limit_) fire();
  }
  uint64_t last_progress() const { return last_progress_; }
  uint64_t limit() const { return limit_; }

 private:
  [[noreturn, gnu::cold, gnu::noinline]] void fire() const;

  const Clock* clock_;
  uint64_t limit_;
  const Registry* registry_;
  uint64_t last_progress_;
};

}  // namespace vpsim::sim
