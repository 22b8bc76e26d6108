// What every pipeline stage is: a unit with activity counters, a stall point
// and an output link it owns (its pipeline registers plus slack), and each
// stage's copy of the plane registers.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "golden/frame/frame.h"
#include "hwmodel/activity.h"
#include "hwmodel/unit.h"
#include "sim/fifo.h"
#include "sim/registry.h"
#include "sim/stall.h"

namespace vpsim::hw {

// An injected random stall this cycle: counted, and the unit does nothing.
inline bool take_stall(std::optional<sim::StallInjector>& s, Activity& a) {
  if (s && s->stall()) {
    ++a.stalled;
    return true;
  }
  return false;
}

// A stage's output link: `latency` groups of pipeline registers (the next
// stage may use a group that many cycles after its push, sim/fifo.h) plus
// `slack` groups (`link_fifo_depth`).
struct LinkTiming {
  int latency = 1, slack = 0;
  size_t depth() const { return size_t(latency + slack); }
};

// A pipeline stage: its activity counts under its name, its busy cycles are
// its progress, and random stalls hit it at the start of a tick (take_stall).
class Stage : public Unit {
 public:
  using Unit::Unit;
  Activity activity;
  std::optional<sim::StallInjector> stalls;
  void progress_counters(std::vector<const uint64_t*>& out) const override { out.push_back(&activity.busy); }
  bool inject_stalls(uint64_t seed, double rate) override {
    stalls.emplace(seed, rate);
    return true;
  }

 protected:
  void register_activity(sim::Registry& r) { activity.register_stats(r.stats(), name()); }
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
