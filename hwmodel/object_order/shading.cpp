#include "hwmodel/object_order/shading.h"

#include <algorithm>

#include "golden/input/errors.h"
#include "hwmodel/object_order/group_probes.h"

namespace vpsim::hw {

// ---- Shader ---------------------------------------------------------------

template <int P, bool C>
Shader<P, C>::Shader(const sim::Clock& clock, const FrameSetup& frame, const std::vector<Section>& sections,
                     sim::Fifo<GradientGroup<P, C>>& in, LinkTiming link)
    : Stage(clock, "shading"), frame_(frame), sections_(sections), in_(in),
      out_(clock, "link.shaded", link.depth(), unsigned(P) * shaded_lane_bits(frame.formats), unsigned(link.latency)),
      alpha_(ops::alpha_mode(frame.mode) && frame.order != ClassifyOrder::Preintegrated),
      cropped_(frame.crop || !frame.clips.empty()) {}

template <int P, bool C>
void Shader<P, C>::register_stats(sim::Registry& registry) {
  register_activity(registry);
  registry.add(out_);
  registry.stats().add_counter(name() + ".lut_reads", "lookups", "classification table reads", &lut_reads);
}

template <int P, bool C>
void Shader<P, C>::register_probes(ProbeBuilder& b) const {
  b.unit(name(), activity, newest_plane(out_), "no usable group on " + in_.name(), out_.name() + " full");
  add_link<P>(b, out_, frame_, PositionWidths(frame_, sections_.front().groups, P));
}

template <int P, bool C>
const typename Shader<P, C>::Columns& Shader<P, C>::columns_of(const GroupPos& pos, const PlaneGeometry& pg) {
  if (pos.section != columns_.section || pos.plane != columns_.plane) {
    const Section& sec = sections_[size_t(pos.section)];
    columns_ = {pos.section, pos.plane, sec.col0, std::max(int64_t(pg.u_lo) + pg.shift_i, int64_t(sec.out_lo)),
                std::min(int64_t(pg.u_hi) + pg.shift_i + 1, int64_t(sec.out_hi))};
  }
  return columns_;
}

template <int P, bool C>
template <bool kCropped, bool kAlpha>
inline uint64_t Shader<P, C>::shade_lanes(const GradientGroup<P, C>& g, const PlaneGeometry& pg, int col0, int v,
                                          uint32_t lanes, ShadedGroup<P>& o) const {
  uint64_t classified = 0;
  // Over all P lanes, unrolled: no loop exit to mispredict where the number of
  // lanes holding a sample changes (at the volume's and the sections' edges).
  // Each lane's weight and colour are written once: a lane without a sample
  // has weight 0, and one not classified here no colour.
#pragma GCC unroll 16
  for (int q = 0; q < P; ++q) {
    const float w = !(lanes >> q & 1) ? 0.0f
                    : kCropped        ? ops::visibility(frame_, pg.pos_i(col0 + q - pg.shift_i), pg.pos_j(v), pg.pos_k)
                                      : 1.0f;
    o.weight[size_t(q)] = w;
    if (!kAlpha || w == 0.0f) {
      o.colour[size_t(q)] = {};
      continue;
    }
    arith::Rgba c;  // classified upstream (pre) or here (post)
    if constexpr (C)
      c = g.colour[size_t(q)];
    else
      c = ops::classify_post(frame_, g.value[size_t(q)]);
    // The hardware shades every such sample; the host skips the arithmetic for
    // the golden's transparent black ones: shading them gives zeros, and a zero
    // colour composites to no change (as the golden, which skips them).
    if (!ops::transparent_black(c)) c = ops::modulate_and_shade(frame_, c, g.gradient[size_t(q)]);
    o.colour[size_t(q)] = c;
    ++classified;
  }
  return classified;
}

template <int P, bool C>
void Shader<P, C>::tick() {
  sim::Fifo<GradientGroup<P, C>>& in = in_;
  sim::Fifo<ShadedGroup<P>>& out = out_;
  if (take_stall(stalls, activity)) return;
  const GradientGroup<P, C>* input = in.visible();
  if (!input) {
    ++activity.starved;
    return;
  }
  ShadedGroup<P>* slot = out.try_push_slot();
  if (!slot) {
    ++activity.blocked;
    return;
  }
  const GradientGroup<P, C>& g = *input;
  ShadedGroup<P>& o = *slot;
  const PlaneGeometry& pg = plane_.of(frame_, g.pos.plane);
  o.pos = g.pos;
  o.valid = 0;
  o.value = g.value;
  o.gradient = g.gradient;
  // The lanes holding a sample, [q0, q1): column col0 + q in the section's
  // window, on a beam inside the volume.
  const Columns& cols = columns_of(g.pos, pg);
  const int v = g.pos.j - pg.shift_j;
  const int col0 = cols.col0 + g.pos.g * P;
  // Both ends computed before the beam's test, so that each is a select rather
  // than a branch (one group in a beam is cut at each end).
  const int q0 = int(std::max(int64_t(0), cols.lo - col0));
  const int q_end = int(std::min(int64_t(P), cols.hi - col0));
  const bool on_beam = (v >= pg.v_lo) & (v <= pg.v_hi);
  const int q1 = on_beam ? q_end : 0;
  if (q0 < q1) o.valid = (~0u >> (32 - q1)) & (~0u << q0);  // lanes q0 .. q1-1
  const uint32_t lanes = o.valid;
  uint64_t classified;
  if (cropped_)
    classified = alpha_ ? shade_lanes<true, true>(g, pg, col0, v, lanes, o)
                        : shade_lanes<true, false>(g, pg, col0, v, lanes, o);
  else
    classified = alpha_ ? shade_lanes<false, true>(g, pg, col0, v, lanes, o)
                        : shade_lanes<false, false>(g, pg, col0, v, lanes, o);
  lut_reads += classified;
  in.drop(g);
  ++activity.busy;
}

// For every P the chip is built for (kLaneCounts), with and without colours.
#define VPSIM_INSTANTIATE(P) \
  template class Shader<P, false>; template class Shader<P, true>;
VPSIM_FOR_LANE_COUNTS(VPSIM_INSTANTIATE)
#undef VPSIM_INSTANTIATE

}  // namespace vpsim::hw
