// The four pipeline modules of the design card, each as P lanes that advance
// one group per cycle: interpolation (slice-memory read, lerp in i over the
// ring, lerp in j over a beam FIFO, lerp between slices), gradient estimation
// (beam FIFOs in j, the ring in i), classification/shading, and compositing
// (hwmodel/compositor.h). Every value is computed by the golden's functions
// (golden/arith/arith.h, golden/arith/sample_ops.h) with the operands the golden uses.
// Each stage is a template on P, the lane count, and C, whether its groups
// carry pre-classified colours (hwmodel/groups.h); the definitions live in
// pipelines.cpp, instantiated for every P of kLaneCounts and both C.
#pragma once

#include <optional>
#include <vector>

#include "golden/frame/frame.h"
#include "golden/arith/sample_ops.h"
#include "hwmodel/groups.h"
#include "hwmodel/slice_memory.h"
#include "hwmodel/stage.h"

namespace vpsim::hw {

// The chip's C for a frame: colours travel with the samples only with pre-classification.
inline bool carries_colours(const FrameSetup& f) { return f.order == ClassifyOrder::Pre; }

// Walks sections, then planes (in compositing order), beams -1 .. Nj and the
// section's groups of the sample grid; when the four slices a plane needs are
// on chip, reads each lane's column from them: V(t), V(t+1), Dk(t), Dk(t+1)
// [, colours of V(t), V(t+1)].
template <int P, bool C>
class Sequencer {
 public:
  Sequencer(const FrameSetup& frame, SliceMemory& slices, SliceLoader& loader, const std::vector<int>& plane_order,
            int sections, uint32_t voxel_max);
  void tick(sim::Fifo<ColumnGroup<P, C>>& out);
  bool done() const { return section_ == sections_; }
  int planes_read() const { return section_ * int(planes_.size()) + plane_index_; }  // over all sections
  // For traces: the plane being issued (-1 when done), its beam j and group g.
  int plane() const { return done() ? -1 : planes_[size_t(plane_index_)]; }
  int section() const { return section_; }  // index in processing order; sections when done
  int beam() const { return j_; }
  int group() const { return g_; }
  Activity activity;
  std::optional<sim::StallInjector> stalls;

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
};

// Lerp in i: lane q needs column i+1, which lane q+1 holds; the last lane
// gets lane 0's column of the next group over the ring, one group later.
template <int P, bool C>
class InterpolateI {
 public:
  explicit InterpolateI(const FrameSetup& frame) : frame_(frame) {}
  void tick(sim::Fifo<ColumnGroup<P, C>>& in, sim::Fifo<ColumnGroup<P, C>>& out);
  Activity activity;
  std::optional<sim::StallInjector> stalls;

 private:
  // Inlined (as sample, finish and emit): called once per busy cycle, and a call
  // saving and restoring every register costs more than its loop overhead.
  using Group = ColumnGroup<P, C>;
  // Into `o`, a slot of the output link (every stage writes its output in place).
  [[gnu::always_inline]] void lerp_i(const Group& c, const Group* next, Group& o);
  const FrameSetup& frame_;
  PlaneRegisters plane_;
  bool holding_ = false;
  Group held_{};  // valid while holding_
};

// Lerp in j against the previous beam (a beam FIFO of one beam of groups),
// then between slices: the plane's samples of beams -1 .. Nj.
template <int P, bool C>
class InterpolateJK {
 public:
  InterpolateJK(const sim::Clock& clock, const FrameSetup& frame, int groups);
  void tick(sim::Fifo<ColumnGroup<P, C>>& in, sim::Fifo<SampleGroup<P, C>>& out);
  sim::Fifo<ColumnGroup<P, C>>& beam_fifo() { return beam_; }
  Activity activity;
  std::optional<sim::StallInjector> stalls;

 private:
  [[gnu::always_inline]] void sample(const ColumnGroup<P, C>& lo, const ColumnGroup<P, C>& hi, SampleGroup<P, C>& s);
  const FrameSetup& frame_;
  PlaneRegisters plane_;
  sim::Fifo<ColumnGroup<P, C>> beam_;
  bool draining_ = false;  // emitting the plane's last beam (its j+1 neighbour is itself)
};

// Central differences: j from two beam FIFOs, i over the ring (the group
// before and after), k interpolated upstream. Emits beams 0 .. Nj-1.
// Beam FIFO 1 holds beam j (the next centres), beam FIFO 2 beam j-1, which
// serves only as a j-neighbour: its sample values.
template <int P, bool C>
class Gradient {
 public:
  Gradient(const sim::Clock& clock, const FrameSetup& frame, int groups);
  void tick(sim::Fifo<SampleGroup<P, C>>& in, sim::Fifo<GradientGroup<P, C>>& out);
  sim::Fifo<SampleGroup<P, C>>& beam1() { return beam1_; }
  sim::Fifo<BeamValues<P>>& beam2() { return beam2_; }
  Activity activity;
  std::optional<sim::StallInjector> stalls;

 private:
  struct Held {  // a centre group with its neighbours in j, waiting for its right neighbour in i
    BeamValues<P> below, above;
    SampleGroup<P, C> centre;
  };
  // `left`, `right`: the sample values beside lanes 0 and P-1 (over the ring).
  [[gnu::always_inline]] void finish(float left, float right, GradientGroup<P, C>& o);
  [[gnu::always_inline]] void emit(GradientGroup<P, C>& o, const float* next_first);  // into a slot of the output
  const FrameSetup& frame_;
  bool gradients_;
  sim::Fifo<SampleGroup<P, C>> beam1_;
  sim::Fifo<BeamValues<P>> beam2_;
  int drain_ = 0;  // groups of the last two beams to discard (in one cycle)
  bool holding_ = false;
  Held held_{};            // valid while holding_
  bool has_prev_ = false;  // the held group has a left neighbour in its beam:
  float prev_last_ = 0;    // its last lane's sample value
};

// Classification, gradient-magnitude modulation and Phong shading per lane,
// with crop/clip visibility from the fixed-point position registers. A lane
// holds a sample if its ray meets the volume there and its column is one of
// the section's outputs (the halo columns only served as neighbours).
template <int P, bool C>
class Shader {
 public:
  Shader(const FrameSetup& frame, const std::vector<Section>& sections)
      : frame_(frame), sections_(sections),
        alpha_(ops::alpha_mode(frame.mode) && frame.order != ClassifyOrder::Preintegrated),
        cropped_(frame.crop || !frame.clips.empty()) {}
  // Flattened: the per-sample operations (golden/arith/sample_ops.h) inline into the lane loop.
  [[gnu::flatten]] void tick(sim::Fifo<GradientGroup<P, C>>& in, sim::Fifo<ShadedGroup<P>>& out);
  Activity activity;
  uint64_t lut_reads = 0, shaded = 0;
  std::optional<sim::StallInjector> stalls;

 private:
  // The sample-grid columns whose lanes may hold a sample in a section and
  // plane, [lo, hi): in the plane's rays and the section's outputs (int64: the
  // outermost sections' output bounds are the ints' limits). Host-side, derived
  // once per section and plane rather than per group.
  struct Columns {
    int section = -1, plane = -1;
    int col0 = 0;  // the section's
    int64_t lo = 0, hi = 0;
  };
  const Columns& columns_of(const GroupPos& pos, const PlaneGeometry& pg);
  // The lanes of a group that hold a sample (bit q: lane q) into `o`; returns
  // the lanes classified. Crop/clip and alpha are constants of the loop, which
  // then tests neither per lane (most frames have no crop or clip planes).
  template <bool kCropped, bool kAlpha>
  [[gnu::always_inline]] uint64_t shade_lanes(const GradientGroup<P, C>& g, const PlaneGeometry& pg, int col0, int v,
                                              uint32_t lanes, ShadedGroup<P>& o) const;
  const FrameSetup& frame_;
  const std::vector<Section>& sections_;
  bool alpha_;    // classified and shaded here (preintegration shades in the compositor)
  bool cropped_;  // crop or clip planes; else every sample's visibility is 1
  PlaneRegisters plane_;
  Columns columns_;
};

}  // namespace vpsim::hw
