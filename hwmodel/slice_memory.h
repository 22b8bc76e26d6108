// The slice memories and the unit that fills them.
//
// Work is a sequence of entries: (section, slice) pairs, the slices of each
// section in the order its planes need them, section after section
// (hwmodel/sections.h). Entry n holds slot n mod slots while it is needed.
//
// SliceMemory: `slots` voxel slices of one section on chip, one SRAM bank per
// pipeline. Local column l (0 .. groups*P-1, sample-grid column col0 + l) of
// beam j (-1 .. Nj) lives in bank l mod P, so every pipeline reads only its
// own bank. Columns and beams outside the volume hold copies of the edge
// voxels: the edge extension of docs/numerics.md, done once when written.
//
// SliceLoader: the address generator and de-skew. It walks the entries,
// requests every burst holding a voxel of the entry's columns (skipping
// bursts already requested while that entry held a slot), and writes each
// delivered voxel into the entries that hold slots and need it. Voxels
// without one are dropped and read again later (`bursts_reread`); bursts that
// straddle two sections are read once for each (`bursts_section_edge`).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "golden/frame.h"
#include "hwmodel/hw_config.h"
#include "hwmodel/sections.h"
#include "hwmodel/voxel_memory/voxel_memory.h"
#include "sim/registry.h"
#include "sim/sram.h"

namespace vpsim::hw {

class SliceMemory {
 public:
  SliceMemory(const sim::Clock& clock, const FrameSetup& frame, int pipelines, int slots, int groups, int voxel_bits);

  int slots() const { return slots_; }
  int pipelines() const { return pipelines_; }
  int groups_per_beam() const { return groups_; }
  uint64_t storage_bits() const;
  // The voxels of group g (local columns g*P .. g*P + P-1) of beam j in
  // `slot`: lane q's from bank q, all at one address. P must be pipelines().
  template <int P>
  void read_group(int g, int j, int slot, uint16_t (&v)[P]) {
    const size_t a = group_address(g, j, slot);
    for (int q = 0; q < P; ++q) v[q] = banks_[size_t(q)]->read(a);
  }
  void write(int l, int j, int slot, uint16_t v) { banks_[bank_of(l)]->write(address(l, j, slot), v); }
  size_t bank_of(int l) const { return size_t(l & (pipelines_ - 1)); }
  const sim::Sram<uint16_t>& bank(int q) const { return *banks_[size_t(q)]; }  // for traces
  static constexpr unsigned kWritePorts = 4;  // per bank and cycle: half a 2x2x2 block
  void register_stats(sim::Registry& registry);

 private:
  size_t group_address(int g, int j, int slot) const {
    return (size_t(slot) * size_t(beams_) + size_t(j + 1)) * size_t(groups_) + size_t(g);
  }
  size_t address(int l, int j, int slot) const { return group_address(l >> lane_bits_, j, slot); }
  int pipelines_, lane_bits_, slots_, groups_, beams_;
  std::vector<std::unique_ptr<sim::Sram<uint16_t>>> banks_;
};

class SliceLoader {
 public:
  // `order`: slices in the order the planes need them (the same in every
  // section). `burst_depth`: slices (along k) one burst spans; slices
  // sharing bursts get their slots together, so each burst is read once per
  // section.
  SliceLoader(const sim::Clock& clock, const FrameSetup& frame, VoxelMemory& memory, SliceMemory& slices,
              std::vector<int> order, std::vector<Section> sections, int burst_depth);

  int entry(int section, int t) const { return section * nk_ + seq_of_[size_t(t)]; }
  int slot_of(int entry) const { return entry % slices_.slots(); }
  // The sequencer: entries before `n` are no longer needed.
  void release_before(int n) { released_ = std::max(released_, n); }
  bool complete(int n) const { return completed_at_[size_t(n)] < clock_.now; }  // written before this cycle
  void tick();
  bool done() const;
  bool made_progress() { return std::exchange(progress_, false); }

  uint64_t requested_bursts() const { return requested_; }
  uint64_t reread_bursts() const { return reread_; }
  uint64_t section_edge_bursts() const { return section_edge_; }
  uint64_t voxel_writes() const { return writes_; }
  // For traces: slices given a slot so far (by sequence index), slices released,
  // voxel writes waiting in the de-skew buffer, bursts queued but not requested.
  int entries_allocated() const { return allocated_; }  // for traces
  int entries_released() const { return released_; }
  size_t write_buffer() const { return pending_.size() - pending_head_; }
  size_t queued_bursts() const { return queue_.size() - next_request_; }
  void register_stats(sim::Registry& registry);

 private:
  void allocate_next();
  void issue();
  void accept(const BurstResponse& r);
  void store(int i, int j, int n, int slot, int col0, uint16_t v);  // entry n: its slot and section's col0
  void write_back();
  int entries() const { return int(sections_.size()) * nk_; }
  const Section& section_of(int n) const { return sections_[size_t(n / nk_)]; }

  const sim::Clock& clock_;
  const FrameSetup& frame_;
  VoxelMemory& memory_;
  SliceMemory& slices_;
  int nk_;
  std::vector<int> order_;             // slice t by sequence index within a section
  std::vector<int> seq_of_;            // sequence index by slice t
  std::vector<Section> sections_;      // in processing order
  std::vector<int> group_end_;         // by sequence index: last index of the slices sharing its bursts
  int allocated_ = 0;                  // entries [0, allocated_) hold (or held) a slot
  int released_ = 0;
  int window_ = 0;                     // local columns of a section (groups x P)
  size_t slot_voxels_ = 0;             // window_ x Nj
  std::vector<uint8_t> written_;       // per slot, window_ x Nj: voxel (l, j) on chip
  std::vector<int> remaining_;         // per entry: voxel writes (edge copies included) still missing
  std::vector<uint64_t> completed_at_; // per entry: cycle of its last write
  struct PendingWrite {
    int l, j, n, slot;  // local column, beam, entry and its slot
    uint16_t v;
  };
  std::vector<PendingWrite> pending_;  // the de-skew write buffer, in arrival order
  size_t pending_head_ = 0;
  uint64_t peak_pending_ = 0;
  struct Queued {
    uint32_t burst;
    int section;  // whose entry asked for it
  };
  std::vector<Queued> queue_;          // bursts to request, in order
  size_t next_request_ = 0;
  int next_module_ = -1;               // module of queue_[next_request_], once looked up
  std::array<int, 2> burst_step_{1, 1};  // voxels per burst along i and j
  // Per burst: entries below this get its voxels (it was requested, or is
  // queued, while they held slots). -1: never requested.
  std::vector<int> covers_until_;
  std::vector<int> issued_for_;        // per burst: section it was last issued for, -1: never
  uint64_t requested_ = 0, reread_ = 0, section_edge_ = 0, writes_ = 0;
  bool progress_ = false;
};

}  // namespace vpsim::hw
