// VoxelMemory: the SDRAM voxel memory, the only place the volume lives in the model.
//
// Interface (pipeline clock):
//   request_fifo(m)  one per module; the consumer pushes BurstRequest{tag, burst} into
//                    the FIFO of the module that holds the burst (mapper().location(b).module),
//                    optionally with that location (located, where);
//                    each module accepts at most one request per pipeline cycle.
//   response_fifo()  one merged FIFO of BurstResponse{tag, burst, words}. Within a module
//                    responses come in request order; across modules in order of
//                    completion (modules take turns when several finish in one cycle).
//   tick()           once per pipeline cycle.
//
// Inside, each module has a controller with a small in-order queue: READs are issued
// strictly in request order, and while the oldest waits, the controller may PRECHARGE
// and ACTIVATE the banks of younger requests (bank interleaving hides row misses).
// Open-page policy. Every bank keeps "earliest cycle this may happen again" stamps;
// one command per memory cycle per module. A READ is issued only with a free return
// slot, so a full response FIFO stalls the module and never drops data. The memory
// clock advances by an accumulator (mem_ratio memory cycles per pipe_ratio pipeline
// cycles), so e.g. 133 vs 125 MHz runs 1 or 2 memory cycles per tick deterministically.
// docs/voxel_memory.md has the timing rules, the formulas and the stats.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "golden/volumes/volume.h"
#include "hwmodel/unit.h"
#include "hwmodel/voxel_memory/sdram_config.h"
#include "hwmodel/voxel_memory/voxel_mapper.h"
#include "sim/clock.h"
#include "sim/fifo.h"
#include "sim/host_memory.h"
#include "sim/registry.h"
#include "sim/stall.h"

namespace vpsim::hw {

struct BurstRequest {
  uint64_t tag = 0;    // the consumer's own; returned unchanged
  uint32_t burst = 0;  // burst id from the mapper
  // Optional: mapper().location(burst), when the consumer worked it out to pick the
  // module's FIFO anyway (the memory then need not decode the burst id again).
  bool located = false;
  BurstLocation where{};
};

struct BurstResponse {
  uint64_t tag = 0;
  uint32_t burst = 0;
  std::array<uint16_t, kBurstWords> words{};  // word w holds mapper().voxels_of(burst).at[w]; padding 0
};

class VoxelMemory final : public Unit {
 public:
  // Validates `config` (ConfigError) and stores `volume` in the configured layout.
  VoxelMemory(const sim::Clock& clock, const SdramConfig& config, const Volume& volume,
              std::string name = "voxmem");
  VoxelMemory(const VoxelMemory&) = delete;
  VoxelMemory& operator=(const VoxelMemory&) = delete;

  sim::Fifo<BurstRequest>& request_fifo(unsigned module) { return *modules_.at(module).requests; }
  sim::Fifo<BurstResponse>& response_fifo() { return response_; }
  const sim::Fifo<BurstRequest>& request_fifo(unsigned module) const { return *modules_.at(module).requests; }
  const sim::Fifo<BurstResponse>& response_fifo() const { return response_; }
  const VoxelMapper& mapper() const { return mapper_; }
  const SdramConfig& config() const { return config_; }

  // Seeded random stalls of the response side (timing only: no delivery in a stalled
  // cycle, so return slots fill and modules back off; data never changes).
  bool inject_stalls(uint64_t seed, double rate) override {
    stall_.emplace(seed, rate);
    return true;
  }

  void tick();

  // Nothing accepted and undelivered, nothing waiting in a request FIFO.
  bool idle() const;

  // The FIFOs, the unit's state for dumps, and every statistic, under `name`.
  // (The request and response FIFOs are the controllers' queues: not counted in
  // the registry's storage_bits, the chip's on-chip SRAM.)
  void register_stats(sim::Registry& registry) override;
  // Every module's queues, commands and open rows, and the totals as counters.
  void register_probes(ProbeBuilder& probes) const override;
  std::string describe() const;

  struct Counters {
    uint64_t bursts = 0;      // responses delivered
    uint64_t row_hits = 0;    // READs to an already open row
    uint64_t row_misses = 0;  // READs that needed an ACTIVATE
    uint64_t activates = 0, precharges = 0, refreshes = 0;  // commands
    uint64_t busy = 0;        // pipeline cycles with a request queued or in flight
  };
  const Counters& counters(unsigned module) const { return modules_[module].n; }
  // For traces: a module's controller queue, reads in flight, refreshes owed, and
  // each bank's open row (-1: precharged).
  unsigned modules() const { return unsigned(modules_.size()); }
  unsigned queued(unsigned m) const { return modules_[m].q_count; }
  unsigned in_flight(unsigned m) const { return modules_[m].r_count; }
  unsigned refresh_due(unsigned m) const { return modules_[m].refresh_due; }
  int64_t open_row(unsigned m, unsigned bank) const { return modules_[m].banks[bank].open_row; }
  Counters totals() const;
  uint64_t mem_cycles() const { return mem_now_; }
  uint64_t bytes_read() const { return totals().bursts * config_.burst_bytes(); }
  uint64_t latency_max() const { return latency_max_; }  // pipeline cycles, accept to visible
  double latency_avg() const;
  double bytes_per_cycle() const;  // bytes delivered per pipeline cycle since cycle 0
  double gbytes_per_s() const;     // the same at the pipeline clock

 private:
  static constexpr unsigned kQueueSlots = 16;  // >= queue_depth (validated <= 16)
  static constexpr uint64_t kNever = ~uint64_t(0);

  struct Bank {
    int64_t open_row = -1;  // -1: precharged
    uint64_t act_ok = 0;    // earliest ACTIVATE (tRP after PRE, tRC after ACT, tRFC after REF)
    uint64_t pre_ok = 0;    // earliest PRECHARGE (tRAS after ACT, a burst after READ)
    uint64_t read_ok = 0;   // earliest READ (tRCD after ACT)
    unsigned queued = 0;    // requests in the controller's queue for this bank
  };
  struct Pending {  // accepted, READ not yet issued
    uint64_t tag, accepted;  // accepted: pipeline cycle
    uint32_t burst, row, bank;
    bool activated;  // an ACTIVATE was issued for it: a row miss
  };
  struct InFlight {  // READ issued; data complete at memory cycle `done`
    uint64_t tag, accepted, done;
    uint32_t burst;
  };
  struct Module {
    std::unique_ptr<sim::Fifo<BurstRequest>> requests;
    std::vector<Bank> banks;
    std::array<Pending, kQueueSlots> queue;
    unsigned q_head = 0, q_count = 0;
    std::vector<InFlight> ret;  // return_depth slots, a ring
    unsigned r_head = 0, r_count = 0;
    uint64_t next_done = kNever;  // ret[r_head].done, or never with nothing in flight
    uint64_t act_any_ok = 0;   // tRRD
    uint64_t read_any_ok = 0;  // tCCD and the data bus
    uint64_t next_refresh = kNever;
    unsigned refresh_due = 0;
    uint64_t wake = 0;  // no command can issue before this memory cycle
    Counters n;
  };

  void store(const Volume& volume);
  void accept(unsigned m);
  void module_cycle(Module& mod, uint64_t now);
  void refresh_step(Module& mod, uint64_t now);
  void precharge(Module& mod, Bank& b, uint64_t now);
  uint64_t first_chance(const Module& mod) const;
  void deliver(unsigned first, uint64_t ready);
  bool drain(Module& mod);
  void tick_ideal(bool stalled);
  void respond(Module& mod, uint64_t tag, uint32_t burst, uint64_t accepted);

  const sim::Clock* clock_;
  SdramConfig config_;
  VoxelMapper mapper_;
  std::vector<Module> modules_;
  // What the SDRAM holds, by burst id: burst b's words at [8b, 8b+8), padding 0.
  // The host's copy is the size of the volume whatever the organisation (by
  // address, 64 modules x 32 banks x 64 KiB rows took 256 MiB for an 8^3
  // volume); where each burst lives is the mapper's, and only the timing uses it.
  sim::ZeroedArray<uint16_t> storage_;  // huge pages: the whole volume, touched as it is stored
  sim::Fifo<BurstResponse> response_;
  std::optional<sim::StallInjector> stall_;

  // Cached config, in the units the hot path uses.
  // mem_ratio memory cycles per pipe_ratio pipeline cycles = mem_whole + mem_rem / pipe_ratio.
  uint64_t pipe_ratio_, mem_whole_, mem_rem_, acc_ = 0, mem_now_ = 0;
  uint32_t beats_, read_gap_, read_to_done_;
  unsigned rr_ = 0;  // module that delivers first next cycle
  uint64_t latency_sum_ = 0, latency_max_ = 0;
};

}  // namespace vpsim::hw
