// The gradient module: central differences per lane, j from two beam FIFOs,
// i over the ring, k interpolated upstream (golden/arith/sample_ops.h).
// Instantiated in gradient.cpp for every P of kLaneCounts and both C.
#pragma once

#include <optional>
#include <vector>

#include "golden/frame/frame.h"
#include "golden/arith/sample_ops.h"
#include "hwmodel/object_order/groups.h"
#include "hwmodel/object_order/stage.h"

namespace vpsim::hw {

// Central differences: j from two beam FIFOs, i over the ring (the group
// before and after), k interpolated upstream. Emits beams 0 .. Nj-1.
// Beam FIFO 1 holds beam j (the next centres), beam FIFO 2 beam j-1, which
// serves only as a j-neighbour: its sample values.
template <int P, bool C>
class Gradient final : public Stage {
 public:
  Gradient(const sim::Clock& clock, const FrameSetup& frame, int groups, sim::Fifo<SampleGroup<P, C>>& in,
           LinkTiming link);
  void tick();
  sim::Fifo<GradientGroup<P, C>>& out() { return out_; }  // "link.gradients"
  void register_stats(sim::Registry& registry) override;
  void register_probes(ProbeBuilder& probes) const override;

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
  sim::Fifo<SampleGroup<P, C>>& in_;
  sim::Fifo<GradientGroup<P, C>> out_;
  sim::Fifo<SampleGroup<P, C>> beam1_;
  sim::Fifo<BeamValues<P>> beam2_;
  int drain_ = 0;  // groups of the last two beams to discard (in one cycle)
  bool holding_ = false;
  Held held_{};            // valid while holding_
  bool has_prev_ = false;  // the held group has a left neighbour in its beam:
  float prev_last_ = 0;    // its last lane's sample value
};

}  // namespace vpsim::hw
