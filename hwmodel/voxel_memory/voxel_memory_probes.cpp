// What traces see of the voxel memory (docs/traces.md): per module its queues,
// commands and open rows, and the totals of its stats as counters.
#include <algorithm>

#include "hwmodel/probe_builder.h"
#include "hwmodel/voxel_memory/voxel_memory.h"

namespace vpsim::hw {

using sim::bits_for;
using sim::signed_bits_for;

void VoxelMemory::register_probes(ProbeBuilder& b) const {
  sim::ProbeSet& s = b.signals();
  const std::string& name = this->name();
  const SdramConfig& mc = config_;
  b.fifo(response_, rate::kMemory);
  const unsigned per_tick = unsigned((mc.mem_ratio() + mc.pipe_ratio() - 1) / mc.pipe_ratio());
  const unsigned cmd_bits = bits_for(per_tick);
  for (unsigned m = 0; m < modules(); ++m) {
    const std::string n = name + ".m" + std::to_string(m);
    const Counters& k = counters(m);
    b.fifo(request_fifo(m), rate::kMemory);
    s.add_level(n + ".queued", bits_for(mc.queue_depth), "requests in the controller's queue",
                [this, m] { return uint64_t(queued(m)); }, rate::kMemory);
    s.add_level(n + ".in_flight", bits_for(mc.return_depth), "READs issued, data not yet delivered",
                [this, m] { return uint64_t(in_flight(m)); }, rate::kMemory);
    s.add_level(n + ".refresh_due", 8, "REFRESHes owed",
                [this, m] { return uint64_t(std::min(255u, refresh_due(m))); }, rate::kBank);
    s.add_increase(n + ".busy", 1, "a request queued or in flight", [&k] { return k.busy; }, rate::kActivity);
    s.add_increase(n + ".activates", cmd_bits, "ACTIVATE commands this pipeline cycle", [&k] { return k.activates; },
                   rate::kBank);
    s.add_increase(n + ".reads", cmd_bits, "READ commands this pipeline cycle (row hits + row misses)",
                   [&k] { return k.row_hits + k.row_misses; }, rate::kMemory);
    s.add_increase(n + ".precharges", cmd_bits, "PRECHARGE commands this pipeline cycle",
                   [&k] { return k.precharges; }, rate::kBank);
    s.add_increase(n + ".refreshes", cmd_bits, "REFRESH commands this pipeline cycle", [&k] { return k.refreshes; },
                   rate::kBank);
    for (unsigned bank = 0; bank < mc.banks; ++bank) {
      const std::string bn = n + ".bank" + std::to_string(bank);
      s.add_level(bn + ".open", 1, "a row is open (activated)",
                  [this, m, bank] { return uint64_t(open_row(m, bank) >= 0); }, rate::kBank);
      s.add_signed(bn + ".row", signed_bits_for(mc.rows_per_bank()), "the open row (-1: precharged)",
                   [this, m, bank] { return open_row(m, bank); }, rate::kBank);
    }
  }
  auto total = [this](uint64_t Counters::*field) { return [this, field] { return totals().*field; }; };
  b.counter(name + ".bursts", "bursts", total(&Counters::bursts));
  b.counter(name + ".bytes", "bytes", [this] { return bytes_read(); });
  b.counter(name + ".row_hits", "bursts", total(&Counters::row_hits));
  b.counter(name + ".row_misses", "bursts", total(&Counters::row_misses));
  b.counter(name + ".activates", "commands", total(&Counters::activates));
  b.counter(name + ".precharges", "commands", total(&Counters::precharges));
  b.counter(name + ".refreshes", "commands", total(&Counters::refreshes));
}

}  // namespace vpsim::hw
