// The interpolation module, P lanes advancing one group per cycle: the
// sequencer reads the slice memories, lerp_i interpolates in i over the ring,
// lerp_jk in j over a beam FIFO and between slices. Every value is computed by
// the golden's functions (golden/arith/) with the operands the golden uses.
// Templates on P, the lane count, and C, whether groups carry pre-classified
// colours (groups.h); instantiated in interpolation.cpp.
#pragma once

#include <optional>
#include <vector>

#include "golden/frame/frame.h"
#include "golden/arith/sample_ops.h"
#include "hwmodel/object_order/groups.h"
#include "hwmodel/object_order/stage.h"
#include "hwmodel/object_order/slice_memory.h"

namespace vpsim::hw {

// Walks sections, then planes (in compositing order), beams -1 .. Nj and the
// section's groups of the sample grid; when the four slices a plane needs are
// on chip, reads each lane's column from them: V(t), V(t+1), Dk(t), Dk(t+1)
// [, colours of V(t), V(t+1)].
template <int P, bool C>
class Sequencer final : public Stage {
 public:
  Sequencer(const sim::Clock& clock, const FrameSetup& frame, SliceMemory& slices, SliceLoader& loader,
            const std::vector<int>& plane_order, int sections, uint32_t voxel_max, LinkTiming link);
  void tick();
  sim::Fifo<ColumnGroup<P, C>>& out() { return out_; }  // "link.columns"
  void register_stats(sim::Registry& registry) override;
  void register_probes(ProbeBuilder& probes) const override;
  bool done() const { return section_ == sections_; }
  int planes_read() const { return section_ * int(planes_.size()) + plane_index_; }  // over all sections
  // For traces: the plane being issued (-1 when done), its beam j and group g.
  int plane() const { return done() ? -1 : planes_[size_t(plane_index_)]; }
  int section() const { return section_; }  // index in processing order; sections when done
  int beam() const { return j_; }
  int group() const { return g_; }

 private:
  int needed_entry(int section, int plane) const;  // the first loader entry a plane needs
  const FrameSetup& frame_;
  int groups_, sections_;
  SliceMemory& slices_;
  SliceLoader& loader_;
  std::vector<int> planes_;
  std::vector<arith::Rgba> colour_of_voxel_;  // pre-classification LUT (C only)
  int section_ = 0, plane_index_ = 0, j_ = -1, g_ = 0;
  int on_chip_ = -1;             // planes_read() whose four slices were found on chip
  int slots_of_plane_[4] = {};   // the slots of its slices t-1 .. t+2 (clamped)
  sim::Fifo<ColumnGroup<P, C>> out_;
};

// Lerp in i: lane q needs column i+1, which lane q+1 holds; the last lane
// gets lane 0's column of the next group over the ring, one group later.
template <int P, bool C>
class InterpolateI final : public Stage {
 public:
  InterpolateI(const sim::Clock& clock, const FrameSetup& frame, int groups, sim::Fifo<ColumnGroup<P, C>>& in,
               LinkTiming link);
  void tick();
  sim::Fifo<ColumnGroup<P, C>>& out() { return out_; }  // "link.lerped_i"
  void register_stats(sim::Registry& registry) override;
  void register_probes(ProbeBuilder& probes) const override;

 private:
  // Inlined (as sample, finish and emit): called once per busy cycle, and a call
  // saving and restoring every register costs more than its loop overhead.
  using Group = ColumnGroup<P, C>;
  // Into `o`, a slot of the output link (every stage writes its output in place).
  [[gnu::always_inline]] void lerp_i(const Group& c, const Group* next, Group& o);
  const FrameSetup& frame_;
  int groups_;
  sim::Fifo<Group>& in_;
  sim::Fifo<Group> out_;
  PlaneRegisters plane_;
  bool holding_ = false;
  Group held_{};  // valid while holding_
};

// Lerp in j against the previous beam (a beam FIFO of one beam of groups),
// then between slices: the plane's samples of beams -1 .. Nj.
template <int P, bool C>
class InterpolateJK final : public Stage {
 public:
  InterpolateJK(const sim::Clock& clock, const FrameSetup& frame, int groups, sim::Fifo<ColumnGroup<P, C>>& in,
                LinkTiming link);
  void tick();
  sim::Fifo<SampleGroup<P, C>>& out() { return out_; }  // "link.samples"
  void register_stats(sim::Registry& registry) override;
  void register_probes(ProbeBuilder& probes) const override;

 private:
  [[gnu::always_inline]] void sample(const ColumnGroup<P, C>& lo, const ColumnGroup<P, C>& hi, SampleGroup<P, C>& s);
  const FrameSetup& frame_;
  sim::Fifo<ColumnGroup<P, C>>& in_;
  sim::Fifo<SampleGroup<P, C>> out_;
  PlaneRegisters plane_;
  sim::Fifo<ColumnGroup<P, C>> beam_;
  bool draining_ = false;  // emitting the plane's last beam (its j+1 neighbour is itself)
};

}  // namespace vpsim::hw
