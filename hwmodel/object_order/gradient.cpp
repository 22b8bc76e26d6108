#include "hwmodel/object_order/gradient.h"

#include <algorithm>

#include "golden/input/errors.h"
#include "hwmodel/object_order/group_probes.h"

namespace vpsim::hw {

// ---- Gradient -------------------------------------------------------------

template <int P, bool C>
Gradient<P, C>::Gradient(const sim::Clock& clock, const FrameSetup& frame, int groups,
                         sim::Fifo<SampleGroup<P, C>>& in, LinkTiming link)
    : Stage(clock, "gradient"), frame_(frame), gradients_(ops::needs_gradient(frame)), in_(in),
      out_(clock, "link.gradients", link.depth(), unsigned(P) * gradient_lane_bits(frame.formats),
           unsigned(link.latency)),
      beam1_(clock, "gradient.beam_fifo1", size_t(groups) + 1,
             unsigned(P * (frame.formats.sample.width() + frame.formats.gradient.width()))),
      beam2_(clock, "gradient.beam_fifo2", size_t(groups) + 1,
             unsigned(P * (frame.formats.sample.width() + frame.formats.gradient.width()))) {}

template <int P, bool C>
void Gradient<P, C>::register_stats(sim::Registry& registry) {
  register_activity(registry);
  registry.add(out_);
  registry.add(beam1_);
  registry.add(beam2_);
}

template <int P, bool C>
void Gradient<P, C>::register_probes(ProbeBuilder& b) const {
  const PositionWidths w(frame_, int(beam1_.capacity()) - 1, P);  // a beam FIFO holds a beam's groups + 1
  // It always pushes into beam FIFO 1 when it takes a group.
  b.unit(name(), activity, newest_plane(beam1_), "no usable group on " + in_.name(),
         out_.name() + " or a beam FIFO not ready");
  b.fifo(beam1_);
  add_head(b.signals(), beam1_, w);
  b.fifo(beam2_);  // sample values only: no position
  add_link<P>(b, out_, frame_, w);
}

template <int P, bool C>
inline void Gradient<P, C>::finish(float left, float right, GradientGroup<P, C>& o) {
  const SampleGroup<P, C>& c = held_.centre;
  o.pos = c.pos;
  // Beams -1 and Nj only served as neighbours: the plane ends with beam Nj-1.
  o.pos.plane_last = o.pos.beam_last && o.pos.j == frame_.pdims[1] - 1;
  o.value = c.value;
  if constexpr (C) o.colour = c.colour;
  if (!gradients_) {
    o.gradient.fill({});
    return;
  }
  for (int q = 0; q < P; ++q) {
    const float l = q > 0 ? c.value[size_t(q - 1)] : left;  // neighbours in i
    const float r = q + 1 < P ? c.value[size_t(q + 1)] : right;
    const float gi = arith::central_difference(l, r);
    const float gj = arith::central_difference(held_.below.value[size_t(q)], held_.above.value[size_t(q)]);
    o.gradient[size_t(q)] = arith::physical_gradient(gi, gj, c.grad_k[size_t(q)], frame_.inv_spacing);
  }
  // ops::gradient_value's rounding, out of the lane loop so the float path stays one loop.
  if (const arith::NumberFormat& f = frame_.formats.gradient; !f.binary32()) [[unlikely]]
    for (arith::Vec3f& g : o.gradient) g = ops::quantize_gradient(f, g);
}

// Finishes the held group. Its neighbours in i come over the ring from the
// groups before and after it; a missing one belongs to a halo column, whose
// gradient is never used (the group's own edge value stands in).
template <int P, bool C>
inline void Gradient<P, C>::emit(GradientGroup<P, C>& o, const float* next_first) {
  const auto& v = held_.centre.value;
  finish(has_prev_ ? prev_last_ : v[0], next_first ? *next_first : v[P - 1], o);
  holding_ = false;
}

template <int P, bool C>
void Gradient<P, C>::tick() {
  sim::Fifo<SampleGroup<P, C>>& in = in_;
  sim::Fifo<GradientGroup<P, C>>& out = out_;
  if (take_stall(stalls, activity)) return;
  const SampleGroup<P, C>* input = in.visible();
  if (holding_ && held_.centre.pos.beam_last) {  // the beam's last group needs no right neighbour
    GradientGroup<P, C>* o = out.try_push_slot();
    if (!o) {
      ++activity.blocked;
      return;
    }
    emit(*o, nullptr);  // and the cycle goes on: the next input needs no output this cycle
    has_prev_ = false;
    if (!input || drain_) {
      ++activity.busy;
      return;
    }
  }
  if (drain_) {  // the plane's last two beams were only neighbours: reset both FIFOs
    VPSIM_CHECK(beam1_.size() == size_t(drain_) && beam2_.size() == size_t(drain_));
    while (beam1_.can_pop()) beam1_.drop();
    while (beam2_.can_pop()) beam2_.drop();
    drain_ = 0;
    ++activity.busy;
    return;
  }
  if (!input) {
    ++activity.starved;
    return;
  }
  const SampleGroup<P, C>& above = *input;
  const int j = above.pos.j;
  if (j == -1) {
    if (!beam1_.can_push()) {
      ++activity.blocked;
      return;
    }
    beam1_.push(above);  // straight from the input slot: one copy
    in.drop(above);
  } else if (j == 0) {
    const SampleGroup<P, C>* centre = beam1_.visible();
    if (!centre || !beam1_.can_push() || !beam2_.can_push()) {
      ++activity.blocked;
      return;
    }
    beam2_.push(BeamValues<P>{centre->value});
    beam1_.drop(*centre);
    beam1_.push(above);
    in.drop(above);
  } else {
    // The new centre (beam j-1) is the held group's right neighbour in i.
    const SampleGroup<P, C>* centre = beam1_.visible();
    const BeamValues<P>* below = beam2_.visible();
    if (!centre || !below || !beam1_.can_push() || !beam2_.can_push()) {
      ++activity.blocked;
      return;
    }
    GradientGroup<P, C>* o = holding_ ? out.try_push_slot() : nullptr;
    if (holding_ && !o) {
      ++activity.blocked;
      return;
    }
    if (o) {
      emit(*o, &centre->value[0]);
      has_prev_ = true;
      prev_last_ = held_.centre.value[P - 1];
    }
    held_.below = *below;
    beam2_.drop(*below);
    // Held across cycles, so a copy; only what finish() reads.
    held_.centre.pos = centre->pos;
    held_.centre.value = centre->value;
    held_.centre.grad_k = centre->grad_k;
    if constexpr (C) held_.centre.colour = centre->colour;
    held_.above.value = above.value;
    holding_ = true;
    beam1_.drop(*centre);
    beam2_.push(BeamValues<P>{centre->value});
    const bool plane_last = above.pos.plane_last;
    beam1_.push(above);
    in.drop(above);
    if (plane_last) drain_ = int(beam1_.capacity()) - 1;  // the groups of one beam in each FIFO
  }
  ++activity.busy;
}

// For every P the chip is built for (kLaneCounts), with and without colours.
#define VPSIM_INSTANTIATE(P) \
  template class Gradient<P, false>; template class Gradient<P, true>;
VPSIM_FOR_LANE_COUNTS(VPSIM_INSTANTIATE)
#undef VPSIM_INSTANTIATE

}  // namespace vpsim::hw
