// Registry: the components of one model, for the watchdog's dump and the end-of-run
// stats. FIFOs, SRAMs and delay lines register once; that also enters their counters
// into Stats as "<name>.pushes", "<name>.storage_bits", ... Units register a describe
// callback that returns their state as text. Nothing here runs per cycle.
#pragma once

#include <functional>
#include <string>
#include <unordered_set>
#include <vector>

#include "sim/banked_sram.h"
#include "sim/delay.h"
#include "sim/fifo.h"
#include "sim/sram.h"
#include "sim/stats.h"

namespace vpsim::sim {

class Registry {
 public:
  explicit Registry(Stats& stats) : stats_(&stats) {}

  // `counted`: its storage enters storage_bits(), a model's on-chip SRAM; the
  // voxel memory's controller queues are reported apart (docs/hwmodel.md).
  template <class T>
  void add(const Fifo<T>& f, bool counted = true) {
    add_component("fifo", f.name(), [&f] { return f.describe(); });
    if (counted) storage_bits_ += f.storage_bits();
    stats_->add_counter(f.name() + ".pushes", "entries", "entries pushed", &f.pushes());
    stats_->add_counter(f.name() + ".pops", "entries", "entries popped", &f.pops());
    stats_->add_counter(f.name() + ".peak_occupancy", "entries",
                        "most slots in use in one cycle (held at its start + pushed in it)", &f.peak_occupancy());
    stats_->add_value(f.name() + ".capacity", "entries", "slots", [&f] { return double(f.capacity()); });
    stats_->add_value(f.name() + ".storage_bits", "bits", "on-chip storage: capacity x entry width",
                      [&f] { return double(f.storage_bits()); });
  }

  template <class T>
  void add(const Sram<T>& s) {
    add_component("sram", s.name(), [&s] { return s.describe(); });
    storage_bits_ += s.storage_bits();
    stats_->add_counter(s.name() + ".reads", "accesses", "reads through the read ports", &s.reads());
    stats_->add_counter(s.name() + ".writes", "accesses", "writes through the write ports", &s.writes());
    stats_->add_counter(s.name() + ".storage_bits", "bits", "on-chip storage: entries x entry width",
                        &s.storage_bits());
  }

  // Every bank as the Sram it stands for: "<name>.bank<q>" and its counters.
  template <class T>
  void add(const BankedSram<T>& s) {
    for (unsigned q = 0; q < s.banks(); ++q) {
      const std::string n = s.bank_name(q);
      add_component("sram", n, [&s, q] { return s.describe(q); });
      storage_bits_ += s.bank_storage_bits();
      stats_->add_counter(n + ".reads", "accesses", "reads through the read ports", &s.reads());
      stats_->add_counter(n + ".writes", "accesses", "writes through the write ports", &s.writes(q));
      stats_->add_counter(n + ".storage_bits", "bits", "on-chip storage: entries x entry width",
                          &s.bank_storage_bits());
    }
  }

  template <class T>
  void add(const Delay<T>& d) {
    add_component("delay", d.name(), [&d] { return d.describe(); });
    stats_->add_counter(d.name() + ".pushes", "values", "values entered into the pipeline", &d.pushes());
  }

  // A unit: its state as one line of text (what it waits for, what it holds).
  void add_unit(const std::string& name, std::function<std::string()> describe) {
    add_component("unit", name, std::move(describe));
  }

  // Every component, in registration order: "  fifo  chain.q6  4/4 entries, ...".
  std::string dump() const;
  Stats& stats() const { return *stats_; }
  // The storage of every counted FIFO and SRAM registered: capacity x entry width.
  uint64_t storage_bits() const { return storage_bits_; }

 private:
  struct Component {
    std::string kind, name;
    std::function<std::string()> describe;
  };
  void add_component(std::string kind, const std::string& name, std::function<std::string()> describe);

  Stats* stats_;
  uint64_t storage_bits_ = 0;
  std::vector<Component> components_;
  std::unordered_set<std::string> names_;
};

}  // namespace vpsim::sim
