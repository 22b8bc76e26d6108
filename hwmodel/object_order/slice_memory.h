// The slice memories and the unit that fills them.
//
// Work is a sequence of entries: (section, slice) pairs, the slices of each
// section in the order its planes need them, section after section
// (hwmodel/object_order/sections.h). Entry n holds slot n mod slots while it is needed.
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

#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "golden/frame/frame.h"
#include "hwmodel/hw_config.h"
#include "hwmodel/object_order/sections.h"
#include "hwmodel/unit.h"
#include "hwmodel/voxel_memory/voxel_memory.h"
#include "sim/banked_sram.h"
#include "sim/host_memory.h"
#include "sim/registry.h"

namespace vpsim::hw {

class SliceMemory final : public Unit {
 public:
  // Where local column l of beam j in `slot` lives. A value, so a unit can keep
  // it in registers in its per-voxel loops.
  struct Layout {
    int lane_bits, groups, beams;
    size_t bank(int l) const { return size_t(l & ((1 << lane_bits) - 1)); }
    size_t group_address(int g, int j, int slot) const {
      return (size_t(slot) * size_t(beams) + size_t(j + 1)) * size_t(groups) + size_t(g);
    }
    size_t address(int l, int j, int slot) const { return group_address(l >> lane_bits, j, slot); }
  };

  SliceMemory(const sim::Clock& clock, const FrameSetup& frame, int pipelines, int slots, int groups, int voxel_bits);

  int slots() const { return slots_; }
  int pipelines() const { return pipelines_; }
  int groups_per_beam() const { return layout_.groups; }
  const Layout& layout() const { return layout_; }
  uint64_t storage_bits() const { return banks_.storage_bits(); }
  // The voxels of group g (local columns g*P .. g*P + P-1) of beam j in S
  // slots, v[s] from slots[s]: lane q's from bank q, all banks at one address.
  // P must be pipelines().
  template <int S, int P>
  void read_groups(int g, int j, const int (&slots)[S], uint16_t (&v)[S][P]) {
    size_t a[S];
    for (int s = 0; s < S; ++s) a[s] = layout_.group_address(g, j, slots[s]);
    banks_.read_rows(a, v);
  }
  // Voxel writes with bank and address already worked out (the loader's write
  // buffer), in order while their banks have write ports this cycle: returns
  // the first not written (BankedSram::write_in_order).
  template <class W, class Written>
  const W* write_in_order(const W* first, const W* last, Written&& written) {
    return banks_.write_in_order(first, last, written);
  }
  const sim::BankedSram<uint16_t>& banks() const { return banks_; }  // for traces
  static constexpr unsigned kWritePorts = 4;  // per bank and cycle: half a 2x2x2 block
  void register_stats(sim::Registry& registry) override;
  void register_probes(ProbeBuilder& probes) const override;

 private:
  int pipelines_, slots_;
  Layout layout_;
  sim::BankedSram<uint16_t> banks_;  // "slices.bank<q>"
};

class SliceLoader final : public Unit {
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

  uint64_t requested_bursts() const { return requested_; }
  uint64_t reread_bursts() const { return reread_; }
  uint64_t section_edge_bursts() const { return section_edge_; }
  uint64_t voxel_writes() const { return writes_; }
  // For traces: slices given a slot so far (by sequence index), slices released,
  // voxel writes waiting in the de-skew buffer, bursts queued but not requested.
  int entries_allocated() const { return allocated_; }  // for traces
  int entries_released() const { return released_; }
  size_t write_buffer() const { return pending_end_ - pending_head_; }
  // Entries of the de-skew write buffer: a response is taken only while fewer
  // wait (one burst's writes may then pass it: write_buffer() can exceed it).
  static constexpr size_t kWriteBuffer = 64;
  size_t queued_bursts() const { return queue_.size() - next_request_; }
  void register_stats(sim::Registry& registry) override;
  void register_probes(ProbeBuilder& probes) const override;
  // Slots given, bursts requested, voxels accepted and written: each counts here.
  void progress_counters(std::vector<const uint64_t*>& out) const override { out.push_back(&progress_); }

 private:
  // The next entry gets a slot now: the entry holding its slot is released,
  // and the whole group sharing its bursts fits or the current plane needs it
  // (then it takes what fits: re-reads). Inline: tick tests it every cycle.
  bool can_allocate() const {
    const int slots = slices_.slots();
    return allocated_ < entries_ && allocated_ - slots < released_ &&
           (next_group_end_ - slots < released_ || allocated_ <= released_ + 3);
  }
  void allocate_next();
  void drop_requested();
  void issue();
  void accept(const BurstResponse& r);
  struct PendingWrite;
  PendingWrite* store_edge(PendingWrite* out, int i, int j, int l, uint32_t n, int slot, uint16_t v) const;
  void make_room();
  void write_back();
  int entries() const { return entries_; }
  // Last entry of the group of slices sharing entry n's bursts.
  int group_end(int n) const { return n / nk_ * nk_ + group_end_[size_t(n % nk_)]; }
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
  int entries_ = 0;                    // sections x Nk
  int allocated_ = 0;                  // entries [0, allocated_) hold (or held) a slot
  int next_group_end_ = 0;             // group_end(allocated_)
  struct Holder {                      // per slice t: its latest entry given a slot
    int entry = -(1 << 30), col0 = 0;
    uint8_t* written = nullptr;        // its slot's part of written_
    size_t base = 0;                   // its slot's bank address of local column 0, beam 0
  };
  std::vector<Holder> holder_;
  struct Decode {                      // what accept needs of the frame, in registers
    size_t pi, pj, pk;                 // object axes of i, j, k
    int t_of_k0, t_per_k;              // t = t_of_k0 + t_per_k * k
    unsigned ni_inner, nj_inner;       // Ni - 2, Nj - 2: (i - 1) below it means no edge copies along i
    unsigned window;
    int groups, lane_bits, lane_mask;
    struct {
      int i, j, slice;                 // word w's voxel (i, j) relative to the burst's first, and slice[] of its t
      int beam;                        // j x groups: its bank address relative to the first beam's
    } word[kBurstWords];
    struct { int t; unsigned words; } slice[kBurstWords];  // the burst's slices: t relative to the first, their words
    int slices;                        // entries of slice[]
    int span_i, span_j;                // largest word offsets along i and j
  } decode_{};
  int released_ = 0;
  int window_ = 0;                     // local columns of a section (groups x P)
  size_t slot_voxels_ = 0;             // window_ x Nj
  std::vector<uint8_t> written_;       // per slot, window_ x Nj: voxel (l, j) on chip (set only for the
                                       // first word in the window of a burst's slice: it stands for all)
  std::vector<int> remaining_;         // per entry: voxel writes (edge copies included) still missing
  std::vector<uint64_t> completed_at_; // per entry: cycle of its last write
  struct PendingWrite {  // a voxel write, its bank and address worked out when stored
    uint32_t addr;
    uint16_t v;
    uint8_t bank;         // here, not last: the stores need no packing of addr and entry into one
    uint32_t entry;
  };
  std::vector<PendingWrite> pending_;  // the de-skew write buffer: [head, end) in arrival order
  size_t pending_head_ = 0, pending_end_ = 0;
  size_t burst_writes_max_ = 0;        // most writes one burst can add, edge copies included
  uint64_t peak_pending_ = 0;
  struct Queued {
    uint32_t burst;
    int section;  // whose entry asked for it
  };
  std::vector<Queued> queue_;          // bursts to request, in order, from next_request_
  size_t next_request_ = 0;            // those before it were requested
  sim::Fifo<BurstRequest>* next_fifo_ = nullptr;  // of queue_[next_request_]'s module, once looked up
  BurstLocation next_location_{};                 // and its location
  std::array<int, 2> burst_step_{1, 1};  // voxels per burst along i and j
  uint32_t burst_stride_i_ = 1;          // burst id step from one burst to the next along i
  // Per burst (huge pages: millions of bursts, read in a scattered order), 0
  // for none as the arrays start: entries below this get its voxels (it was
  // requested, or is queued, while they held slots); and the section it was
  // last issued for plus one.
  sim::ZeroedArray<int> covers_until_;
  sim::ZeroedArray<int> issued_for_;
  uint64_t requested_ = 0, reread_ = 0, section_edge_ = 0, writes_ = 0;
  uint64_t progress_ = 0;
};

}  // namespace vpsim::hw
