#include "hwmodel/compositor.h"

namespace vpsim::hw {

template <int P>
Compositor<P>::Compositor(const sim::Clock& clock, const FrameSetup& frame, const std::vector<Section>& sections,
                          int last_plane)
    : clock_(clock), frame_(frame), sections_(sections), last_plane_(last_plane),
      states_(clock, "compositor.ray_states", size_t(frame.base_width) * size_t(frame.base_height), 160, unsigned(P),
              unsigned(P)),
      base_(frame.base_width, frame.base_height) {}

// The golden's per-sample steps (golden/raycaster.cpp render_band), on the
// operands that arrived through the pipeline.
template <int P>
inline void Compositor<P>::update(ops::RayState& r, const ShadedGroup<P>& g, int q) const {
  const float value = g.value[size_t(q)];
  const float previous = r.previous;
  const bool had_previous = r.has_previous;
  r.previous = value;
  r.has_previous = true;
  const float w = g.weight[size_t(q)];
  if (w == 0.0f) return;
  if (!ops::alpha_mode(frame_.mode)) {
    ops::accumulate_value(frame_, r, value);
    return;
  }
  arith::Rgba c = g.colour[size_t(q)];
  if (frame_.order == ClassifyOrder::Preintegrated) {
    if (!had_previous) return;  // no segment yet
    c = ops::modulate_and_shade(frame_, ops::classify_preintegrated(frame_, previous, value), g.gradient[size_t(q)]);
  }
  ops::composite(frame_, r, c, w);
}

template <int P>
void Compositor<P>::tick(sim::Fifo<ShadedGroup<P>>& in) {
  if (flushing_) {  // finished rays into the base-plane memory
    const size_t total = size_t(frame_.base_width) * size_t(frame_.base_height);
    for (int q = 0; q < P && flushed_ < total; ++q, ++flushed_)
      base_.pixels[flushed_] = ops::finish_ray(frame_, states_.read(flushed_));
    ++activity.busy;
    return;
  }
  if (stalls && stalls->stall()) {
    ++activity.stalled;
    return;
  }
  if (!usable(in, clock_.now)) {
    ++activity.starved;
    return;
  }
  const ShadedGroup<P>& g = in.front();
  if (g.valid) {
    const PlaneGeometry& pg = plane_.of(frame_, g.pos.plane);
    const int v = g.pos.j - pg.shift_j;
    for (int q = 0; q < P; ++q) {
      if (!((g.valid >> q) & 1u)) continue;
      const int u = sections_[size_t(g.pos.section)].col0 + g.pos.g * P + q - pg.shift_i;
      const size_t addr = size_t(v) * size_t(frame_.base_width) + size_t(u);
      ops::RayState r = states_.read(addr);
      ++samples;
      if (r.done) continue;
      update(r, g, q);
      states_.write(addr, r);
      ++composites;
    }
  }
  ++activity.busy;
  if (g.pos.plane_last && g.pos.plane == last_plane_ && g.pos.section == int(sections_.size()) - 1) flushing_ = true;
  in.pop();
}

template class Compositor<1>;
template class Compositor<2>;
template class Compositor<4>;
template class Compositor<8>;
template class Compositor<16>;

}  // namespace vpsim::hw
