// What a trace can see of the chip. An observer passed to simulate() gets, once
// before cycle 0, a ChipProbes: every waveform signal (sim::ProbeSet), the
// pipeline units with their activity counters, the buffers with their fill,
// and the memory side's counters, each named as its quantity in stats.json (or
// by a rule of docs/traces.md, "Names"). It is then called once per cycle,
// between cycles, and once at the end. Everything it reads is const: tracing changes no cycle
// and no bit. Without an observer none of this is built and the clock loop
// pays one predictable branch per cycle.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "golden/frame/frame.h"
#include "hwmodel/hw_config.h"
#include "hwmodel/activity.h"
#include "sim/probe.h"

namespace vpsim::hw {

// A pipeline unit: its activity counters (at most one grows per cycle) and the
// plane of the group it handled last, for timelines and per-plane series.
struct UnitTrace {
  std::string name;  // the stats name: "interp.sequencer", "gradient", ...
  const Activity* activity = nullptr;
  std::function<int()> plane;  // -1: none yet; kFlushPlane: finishing rays
  std::string starved, blocked;  // what starved and blocked mean for this unit
};
inline constexpr int kFlushPlane = -2;

// A buffer whose fill a timeline plots, named as the waveform signal of its fill:
// "link.samples.count" (a FIFO's), "loader.write_buffer", "loader.slots_used".
struct BufferTrace {
  std::string name;
  uint64_t capacity = 0;  // a FIFO's slots; the write buffer's threshold (kWriteBuffer)
  std::function<uint64_t()> fill;
};

// A counter of the chip over the whole run (its total so far), for per-plane
// series and timeline rates: `name` is its stat's ("voxmem.bursts"), or a
// documented sum of stats ("slices.reads": every bank's reads).
struct CounterTrace {
  std::string name, unit;
  std::function<uint64_t()> total;
};

struct ChipProbes {
  sim::ProbeSet signals;             // every waveform signal, in scope order
  std::vector<UnitTrace> units;      // in data-flow order, sequencer first
  std::vector<BufferTrace> buffers;
  std::vector<CounterTrace> counters;  // the memory side's, then the samples
  double clock_mhz = 0;
  int pipelines = 0, planes = 0;
  // Sectioning: `sections` sections of `planes` planes each; planes_issued counts
  // across them (the per-plane CSV has planes x sections rows). One until the chip
  // sections the base plane.
  int sections = 1;
  std::function<int()> section;        // the section the sequencer is issuing
  std::function<int()> planes_issued;  // planes the sequencer has issued completely
  std::vector<int> plane_order;        // plane by issue index (compositing order)
  int slice_of(int plane) const { return plane / supersampling; }
  int supersampling = 1;
  // The counter of that name (VPSIM_CHECK: it exists).
  const CounterTrace& counter(const std::string& name) const;
  uint64_t estimated_cycles = 0;  // cycle_bound(): ideal memory, no sectioning (a lower bound)
};

class ChipObserver {
 public:
  virtual ~ChipObserver() = default;
  virtual void attach(const ChipProbes& probes) = 0;  // once, before cycle 0
  virtual void cycle(uint64_t now) = 0;                // after every unit ran in cycle `now`
  virtual void finish(uint64_t cycles) = 0;            // after the last cycle
};

}  // namespace vpsim::hw
