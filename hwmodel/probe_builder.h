// How a unit tells traces what it has (hwmodel/chip_probes.h): waveform
// signals, its timeline row, buffers and counters, each named as its quantity
// in stats.json (docs/traces.md, "Names"). Used only while an observer is
// attached; every getter reads state through const references, between cycles.
#pragma once

#include <functional>
#include <string>
#include <utility>

#include "hwmodel/activity.h"
#include "hwmodel/chip_probes.h"
#include "sim/fifo.h"
#include "sim/probe.h"

namespace vpsim::hw {

// Expected changes per cycle of a signal (size estimates only), from a vp500
// 256^3 frame: a group index moves every cycle, a beam every G cycles, activity
// toggles at the few stalls, the memory side changes every few cycles.
namespace rate {
inline constexpr double kEveryCycle = 1.0, kPerBeam = 0.02, kPerPlane = 0.001, kActivity = 0.03, kFifo = 0.05,
                        kMemory = 0.4, kBank = 0.005;
}

class ProbeBuilder {
 public:
  explicit ProbeBuilder(ChipProbes& probes) : cp_(probes) {}
  sim::ProbeSet& signals() { return cp_.signals; }
  ChipProbes& probes() { return cp_; }

  // A pipeline unit: its four activity signals and its timeline row.
  void unit(const std::string& name, const Activity& a, std::function<int()> plane, std::string starved,
            std::string blocked) {
    sim::ProbeSet& s = cp_.signals;
    s.add_increase(name + ".busy", 1, "did its work this cycle (valid and ready: the handshake fired)",
                   [&a] { return a.busy; }, rate::kActivity);
    s.add_increase(name + ".starved", 1, "no usable input (input not valid)", [&a] { return a.starved; },
                   rate::kActivity);
    s.add_increase(name + ".blocked", 1, "output full (output not ready)", [&a] { return a.blocked; },
                   rate::kActivity);
    s.add_increase(name + ".stalled", 1, "injected random stall", [&a] { return a.stalled; }, rate::kActivity);
    cp_.units.push_back({name, &a, std::move(plane), std::move(starved), std::move(blocked)});
  }

  // A FIFO: "<fifo>.count", ".valid", ".ready", named from the FIFO, and its
  // fill as a timeline buffer.
  template <class T>
  void fifo(const sim::Fifo<T>& f, double r = rate::kFifo) {
    sim::ProbeSet& s = cp_.signals;
    const std::string& name = f.name();
    s.add_level(name + ".count", sim::bits_for(f.capacity()), "entries held", [&f] { return uint64_t(f.size()); }, r);
    s.add_level(name + ".valid", 1, "holds an entry: the consumer may take it next cycle",
                [&f] { return uint64_t(!f.empty()); }, r);
    s.add_level(name + ".ready", 1, "has a free slot next cycle",
                [&f] { return uint64_t(f.size() < f.capacity()); }, r);
    buffer(name + ".count", f.capacity(), [&f] { return uint64_t(f.size()); });
  }

  // A buffer whose fill a timeline plots, named as the waveform signal of its fill.
  void buffer(std::string name, uint64_t capacity, std::function<uint64_t()> fill) {
    cp_.buffers.push_back({std::move(name), capacity, std::move(fill)});
  }
  // A counter over the whole run, for per-plane series and timeline rates: its stat's name.
  void counter(std::string name, std::string unit, std::function<uint64_t()> total) {
    cp_.counters.push_back({std::move(name), std::move(unit), std::move(total)});
  }

 private:
  ChipProbes& cp_;
};

}  // namespace vpsim::hw
