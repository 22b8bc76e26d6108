// The slice memories and the unit that fills them.
//
// SliceMemory: `slots` voxel slices on chip, one SRAM bank per pipeline. Slice
// t lives in slot t mod slots; sample-grid column i (-1 .. G*P-2) of beam j
// (-1 .. Nj) lives in bank (i+1) mod P, so every pipeline reads only its own
// bank. The halo columns and beams hold copies of the edge voxels: the edge
// extension of docs/numerics.md, done once when the slice is written.
//
// SliceLoader: the address generator and de-skew. It walks slices in the order
// the planes will need them, requests every burst of a slice from the voxel
// memory (skipping bursts already requested while that slice held a slot),
// and writes each delivered voxel whose slice holds a slot. Voxels of slices
// without a slot are dropped and read again later (counted: `reread_bursts`).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "golden/frame.h"
#include "hwmodel/hw_config.h"
#include "hwmodel/voxel_memory/voxel_memory.h"
#include "sim/registry.h"
#include "sim/sram.h"

namespace vpsim::hw {

class SliceMemory {
 public:
  SliceMemory(const sim::Clock& clock, const FrameSetup& frame, int pipelines, int slots, int voxel_bits);

  int slots() const { return slots_; }
  int slot_of(int t) const { return slot_of_[size_t(t)]; }  // t mod slots
  int pipelines() const { return pipelines_; }
  int groups_per_beam() const { return groups_; }
  uint64_t storage_bits() const;
  // Voxel of column i, beam j of slice t, read by the pipeline that owns column i.
  uint16_t read(int i, int j, int t) { return banks_[lane_of(i)]->read(address(i, j, t)); }
  // The voxels of group g (columns -1 + g*P .. g*P + P-2) of beam j, slice t:
  // lane q's from bank q, all at one address. P must be pipelines().
  template <int P>
  void read_group(int g, int j, int t, uint16_t (&v)[P]) {
    const size_t a = group_address(g, j, t);
    for (int q = 0; q < P; ++q) v[q] = banks_[size_t(q)]->read(a);
  }
  void write(int i, int j, int t, uint16_t v) { banks_[lane_of(i)]->write(address(i, j, t), v); }
  int bank_of(int i) const { return lane_of(i); }
  const sim::Sram<uint16_t>& bank(int q) const { return *banks_[size_t(q)]; }  // for traces
  static constexpr unsigned kWritePorts = 4;  // per bank and cycle: half a 2x2x2 block
  void register_stats(sim::Registry& registry);

 private:
  // Columns i >= -1 and P a power of two: lane and group by mask and shift.
  int lane_of(int i) const { return (i + 1) & (pipelines_ - 1); }
  size_t group_address(int g, int j, int t) const {
    return (size_t(slot_of(t)) * size_t(beams_) + size_t(j + 1)) * size_t(groups_) + size_t(g);
  }
  size_t address(int i, int j, int t) const { return group_address((i + 1) >> lane_bits_, j, t); }
  int pipelines_, lane_bits_, slots_, groups_, beams_;
  std::vector<int> slot_of_;  // by slice
  std::vector<std::unique_ptr<sim::Sram<uint16_t>>> banks_;
};

class SliceLoader {
 public:
  // `order`: slices in the order the planes need them.
  // `burst_depth`: slices (along k) that one burst spans; slices sharing
  // bursts get their slots together, so each burst is read once.
  SliceLoader(const sim::Clock& clock, const FrameSetup& frame, VoxelMemory& memory, SliceMemory& slices,
              std::vector<int> order, int burst_depth);

  // The sequencer: slices before sequence index `n` are no longer needed.
  void release_before(int n) { released_ = std::max(released_, n); }
  bool complete(int t) const;  // every voxel of slice t is on chip (written before this cycle)
  void tick();
  bool done() const;
  bool made_progress() { return std::exchange(progress_, false); }

  uint64_t requested_bursts() const { return requested_; }
  uint64_t reread_bursts() const { return reread_; }
  uint64_t voxel_writes() const { return writes_; }
  // For traces: slices given a slot so far (by sequence index), slices released,
  // voxel writes waiting in the de-skew buffer, bursts queued but not requested.
  int slices_allocated() const { return allocated_; }
  int slices_released() const { return released_; }
  size_t write_buffer() const { return pending_.size() - pending_head_; }
  size_t queued_bursts() const { return queue_.size() - next_request_; }
  const std::vector<int>& order() const { return order_; }
  void register_stats(sim::Registry& registry);

 private:
  void allocate_next();
  void issue();
  void accept(const BurstResponse& r);
  void store(int i, int j, int t, uint16_t v);
  void write_back();

  const sim::Clock& clock_;
  const FrameSetup& frame_;
  VoxelMemory& memory_;
  SliceMemory& slices_;
  std::vector<int> order_;             // slice t by sequence index
  std::vector<int> seq_of_;            // sequence index by slice t
  std::vector<int> group_end_;         // by sequence index: last index of the slices sharing its bursts
  int allocated_ = 0;                  // slices order_[0 .. allocated_) hold (or held) a slot
  int released_ = 0;
  size_t slice_voxels_ = 0;                    // Ni x Nj
  std::vector<uint8_t> written_;               // per slot, Ni x Nj: voxel (i, j) on chip
  std::vector<int> remaining_;                 // per slice: voxel writes (edge copies included) still missing
  std::vector<uint64_t> completed_at_;         // per slice: cycle of its last write
  struct PendingWrite {
    int i, j, t;
    uint16_t v;
  };
  std::vector<PendingWrite> pending_;          // the de-skew write buffer, in arrival order
  size_t pending_head_ = 0;
  uint64_t peak_pending_ = 0;
  std::vector<uint32_t> queue_;                // bursts to request, in order
  size_t next_request_ = 0;
  int next_module_ = -1;                       // module of queue_[next_request_], once looked up
  std::array<int, 2> burst_step_{1, 1};        // voxels per burst along i and j
  // Per burst: slices with sequence index below this get its voxels (it was
  // requested, or is queued, while they held slots). -1: never requested.
  std::vector<int> covers_until_;
  std::vector<uint8_t> ever_issued_;
  uint64_t requested_ = 0, reread_ = 0, writes_ = 0;
  bool progress_ = false;
};

}  // namespace vpsim::hw
