// A timeline of the run in the Chrome / Perfetto trace-event JSON format (opens
// in ui.perfetto.dev and chrome://tracing).
//
// Process 1 "pipeline units": per unit two tracks (threads): "<unit> planes",
// one complete ("X") span per sample plane it worked on (first to last busy
// cycle on that plane; args: its busy/starved/blocked/stalled cycles), and
// "<unit> stalls", one span per run of consecutive cycles in the same state
// (starved, blocked, stalled; what each means for the unit is in the
// metadata's "stall_causes"); plus a "sections" track.
// Process 2 "buffers and memory": counters ("C"), one sample per period: the
// mean fill of every buffer, the voxel memory's bandwidth, row-hit fraction
// and commands, and each unit's busy fraction, each named as its quantity in
// stats.json or the VCD (docs/traces.md, "Names").
//
// Times (`ts`, `dur`) are µs at the modelled clock, the format's own unit, with
// no `displayTimeUnit`; ts 0 is the window's first cycle, as time 0 of the VCD.
// Every span also carries its exact absolute `cycle` and `cycles`; every event
// a `cat` (plane, stall, section, counter, __metadata). Events are streamed as the run goes; spans shorter
// than `min_stall` cycles are dropped (counted in the metadata) to bound size.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "hwmodel/chip_probes.h"
#include "traces/files/atomic_file.h"

namespace vpsim {

struct TimelineOptions {
  std::string path;
  uint64_t begin = 0, end = UINT64_MAX;  // cycles; end exclusive
  uint64_t counter_period = 0;           // cycles per counter sample; 0: ~1000-2000 samples over the window
  uint64_t min_stall = 1;                // shorter stall spans are dropped (and counted)
  std::string metadata_json;             // a JSON object naming the run and its resolved config
};

class TimelineWriter {
 public:
  explicit TimelineWriter(TimelineOptions options);  // opens the temporary file
  void attach(const hw::ChipProbes& probes);
  void cycle(uint64_t now) {
    if (now + 1 < options_.begin || now >= options_.end) return;
    if (now + 1 == options_.begin) return baseline();
    step(now);
  }
  void finish(uint64_t cycles);
  AtomicStream& stream() { return stream_; }
  uint64_t events() const { return events_; }
  uint64_t counter_period() const { return period_; }

 private:
  enum State { kIdle, kBusy, kStarved, kBlocked, kStalled };
  struct Unit {
    const hw::UnitTrace* trace = nullptr;
    int tid_planes = 0, tid_stalls = 0;
    uint64_t prev[4] = {};  // busy, starved, blocked, stalled at the end of the previous cycle
    State state = kIdle;
    uint64_t state_start = 0;
    int plane = -1;  // the open plane span (-1: none)
    uint64_t plane_start = 0, last_busy = 0;
    uint64_t at_start[4] = {}, at_last_busy[4] = {};
    uint64_t period_busy = 0;
  };
  void baseline();
  void step(uint64_t now);
  void close_all(uint64_t end);
  void close_stall(Unit& u, uint64_t end);
  void close_plane(Unit& u);
  void emit_counters(uint64_t end);
  void begin_event();
  void span(const char* cat, int pid, int tid, const std::string& name, uint64_t c0, uint64_t c1,
            const std::string& args);
  // Event time: µs since the window's first cycle (the VCD's time 0).
  double ts_us(uint64_t cycle) const { return double(cycle - options_.begin) * us_per_cycle_; }
  void counter(const std::string& name, const char* key, double value, uint64_t c);
  void memory_totals(uint64_t (&t)[6]) const;  // the totals of mem_

  TimelineOptions options_;
  AtomicStream stream_;
  const hw::ChipProbes* probes_ = nullptr;
  std::vector<Unit> units_;
  double us_per_cycle_ = 0;
  uint64_t period_ = 1, period_start_ = 0;
  std::vector<uint64_t> fill_sum_;
  // The voxel memory's bytes, row hits, row misses, activates, precharges and
  // refreshes (kMemoryCounters), and their totals at the period's start.
  const hw::CounterTrace* mem_[6] = {};
  uint64_t mem_at_[6] = {};
  int section_ = -1;
  uint64_t section_start_ = 0;
  bool closed_ = false;
  uint64_t events_ = 0, dropped_ = 0, dropped_cycles_ = 0;
  std::string buf_;
};

}  // namespace vpsim
