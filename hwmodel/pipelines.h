// The four pipeline modules of the design card, each as P lanes that advance
// one group per cycle: interpolation (slice-memory read, lerp in i over the
// ring, lerp in j over a beam FIFO, lerp between slices), gradient estimation
// (beam FIFOs in j, the ring in i), classification/shading, and compositing
// (hwmodel/compositor.h). Every value is computed by the golden's functions
// (golden/arith.h, golden/sample_ops.h) with the operands the golden uses.
#pragma once

#include <optional>
#include <vector>

#include "golden/frame.h"
#include "golden/sample_ops.h"
#include "hwmodel/groups.h"
#include "hwmodel/slice_memory.h"
#include "hwmodel/stage.h"

namespace vpsim::hw {

// Walks planes (in compositing order), beams -1 .. Nj and groups of the sample
// grid; when the four slices a plane needs are on chip, reads each lane's
// column from them: V(t), V(t+1), Dk(t), Dk(t+1) [, colours of V(t), V(t+1)].
class Sequencer {
 public:
  Sequencer(const sim::Clock& clock, const FrameSetup& frame, int pipelines, SliceMemory& slices,
            SliceLoader& loader, const std::vector<int>& plane_order, const std::vector<int>& slice_seq,
            int latency, uint32_t voxel_max);
  void tick(sim::Fifo<ColumnGroup>& out);
  bool done() const { return plane_index_ == int(planes_.size()); }
  int planes_read() const { return plane_index_; }
  int quantities() const { return nq_; }
  Activity activity;
  std::optional<sim::StallInjector> stalls;

 private:
  int needed_seq(int plane) const;  // smallest sequence index of the slices a plane needs
  const sim::Clock& clock_;
  const FrameSetup& frame_;
  int P_, groups_, latency_, nq_;
  SliceMemory& slices_;
  SliceLoader& loader_;
  std::vector<int> planes_;
  const std::vector<int>& slice_seq_;
  std::vector<arith::Rgba> colour_of_voxel_;  // pre-classification LUT
  int plane_index_ = 0, j_ = -1, g_ = 0;
};

// Lerp in i: lane q needs column i+1, which lane q+1 holds; the last lane
// gets lane 0's column of the next group over the ring, one group later.
class InterpolateI {
 public:
  InterpolateI(const sim::Clock& clock, const FrameSetup& frame, int pipelines, int quantities, int latency)
      : clock_(clock), frame_(frame), P_(pipelines), nq_(quantities), latency_(latency) {}
  void tick(sim::Fifo<ColumnGroup>& in, sim::Fifo<ColumnGroup>& out);
  Activity activity;
  std::optional<sim::StallInjector> stalls;

 private:
  ColumnGroup lerp_i(const ColumnGroup& c, const ColumnGroup* next) const;
  const sim::Clock& clock_;
  const FrameSetup& frame_;
  int P_, nq_, latency_;
  std::optional<ColumnGroup> held_;
};

// Lerp in j against the previous beam (a beam FIFO of one beam of groups),
// then between slices: the plane's samples of beams -1 .. Nj.
class InterpolateJK {
 public:
  InterpolateJK(const sim::Clock& clock, const FrameSetup& frame, int pipelines, int groups, int quantities,
                int latency);
  void tick(sim::Fifo<ColumnGroup>& in, sim::Fifo<SampleGroup>& out);
  sim::Fifo<ColumnGroup>& beam_fifo() { return beam_; }
  Activity activity;
  std::optional<sim::StallInjector> stalls;

 private:
  SampleGroup sample(const ColumnGroup& lo, const ColumnGroup& hi) const;
  const sim::Clock& clock_;
  const FrameSetup& frame_;
  int P_, nq_, latency_;
  sim::Fifo<ColumnGroup> beam_;
  bool draining_ = false;  // emitting the plane's last beam (its j+1 neighbour is itself)
};

// Central differences: j from two beam FIFOs, i over the ring (the group
// before and after), k interpolated upstream. Emits beams 0 .. Nj-1.
class Gradient {
 public:
  Gradient(const sim::Clock& clock, const FrameSetup& frame, int pipelines, int groups, int latency);
  void tick(sim::Fifo<SampleGroup>& in, sim::Fifo<GradientGroup>& out);
  sim::Fifo<SampleGroup>& beam1() { return beam1_; }
  sim::Fifo<SampleGroup>& beam2() { return beam2_; }
  Activity activity;
  std::optional<sim::StallInjector> stalls;

 private:
  struct Triple {
    SampleGroup below, centre, above;
  };
  GradientGroup finish(const Triple& t, const SampleGroup* prev, const SampleGroup* next) const;
  const sim::Clock& clock_;
  const FrameSetup& frame_;
  int P_, latency_;
  bool gradients_;
  sim::Fifo<SampleGroup> beam1_, beam2_;
  int drain_ = 0;  // groups of the last two beams still to discard
  std::optional<Triple> held_;
  std::optional<SampleGroup> prev_centre_;
};

// Classification, gradient-magnitude modulation and Phong shading per lane,
// with crop/clip visibility from the fixed-point position registers.
class Shader {
 public:
  Shader(const sim::Clock& clock, const FrameSetup& frame, int pipelines, int latency)
      : clock_(clock), frame_(frame), P_(pipelines), latency_(latency) {}
  void tick(sim::Fifo<GradientGroup>& in, sim::Fifo<ShadedGroup>& out);
  Activity activity;
  uint64_t lut_reads = 0, shaded = 0;
  std::optional<sim::StallInjector> stalls;

 private:
  const sim::Clock& clock_;
  const FrameSetup& frame_;
  int P_, latency_;
};

}  // namespace vpsim::hw
