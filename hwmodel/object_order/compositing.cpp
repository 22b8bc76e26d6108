#include "hwmodel/object_order/compositing.h"

#include <algorithm>
#include <bit>
#include <limits>

#include "golden/input/errors.h"
#include "hwmodel/probe_builder.h"
#include "hwmodel/config_error.h"

namespace vpsim::hw {
namespace {

// A ray state's bits: RGBA in the accumulator formats and one value in the
// sample format (the MIP family's extreme, or preintegration's previous
// sample); its flags ride free. 160 in binary32.
int state_bits(const arith::Formats& f) {
  return 3 * f.accumulator_rgb.width() + f.accumulator_alpha.width() + f.sample.width();
}

}  // namespace

template <int P>
Compositor<P>::Compositor(const sim::Clock& clock, const FrameSetup& frame, const std::vector<Section>& sections,
                          const std::vector<int>& planes, const CompositorConfig& config,
                          sim::Fifo<ShadedGroup<P>>& in)
    : Stage(clock, "compositing"), clock_(clock), frame_(frame), sections_(sections), in_(in),
      last_plane_(planes.back()), config_(config), state_bits_(state_bits(frame.formats)),
      kind_(!ops::alpha_mode(frame.mode)                          ? Kind::Value
            : frame.order == ClassifyOrder::Preintegrated ? Kind::Preintegrated
                                                          : Kind::Alpha),
      blend_(ops::blend_of(frame)),
      states_(clock, "compositor.ray_states",
              [&] {  // Cw x Ch entries; sets cw_ and ch_, declared (and initialised) before states_
                int widest = 1;
                for (const Section& s : sections) {
                  const int lo = std::max(s.out_lo, 0), hi = std::min(s.out_hi, frame.pdims[0]);
                  widest = std::max(widest, hi - lo);
                }
                cw_ = widest + 1;
                ch_ = frame.pdims[1] + 1;
                return size_t(cw_) * size_t(ch_);
              }(),
              state_bits_, unsigned(P + 1), unsigned(P + 1)),  // the lanes' ports and the mover's
      tags_(states_.entries(), 0), pending_(states_.entries(), 0), written_at_(states_.entries(), ~uint64_t(0)),
      base_(frame.base_width, frame.base_height) {
  VPSIM_CHECK(config.section_memory_bits > 0);
  std::fill(base_.pixels.begin(), base_.pixels.end(), ops::finish_ray(frame, ops::RayState{}));
  // What the section memory must hold: at every plane transition a section
  // writes the rays leaving through its far edge and reads those the previous
  // one wrote there, row by row (the order plan_transition queues them in).
  const auto outside = [](const Window& a, const Window& b) {  // columns of a not in b
    return int64_t(std::max(0, std::min(a.u1, b.u0 - 1) - a.u0 + 1) + std::max(0, a.u1 - std::max(a.u0, b.u1 + 1) + 1));
  };
  int64_t held = 0, peak = 0;
  for (int s = 0; s < int(sections.size()); ++s)
    for (size_t n = 1; n < planes.size(); ++n) {
      const Window a = window_of(s, planes[n - 1]), b = window_of(s, planes[n]);
      // Row by row, as queued: the row's leaving rays, then its returning one(s).
      const int64_t rows = std::max(0, std::min(a.v1, b.v1) - std::max(a.v0, b.v0) + 1);
      const int64_t out = s + 1 < int(sections.size()) ? outside(a, b) : 0, back = s > 0 ? outside(b, a) : 0;
      if (rows == 0) continue;
      peak = std::max(peak, held + (rows - 1) * std::max<int64_t>(out - back, 0) + out);
      held += rows * (out - back);
    }
  VPSIM_CHECK_EQ(held, 0);
  section_memory_needed_states = uint64_t(peak);
  if (config.section_memory_states && config.section_memory_states < section_memory_needed_states)
    throw ConfigError("section_memory_states",
                      "the section memory holds " + std::to_string(config.section_memory_states) +
                          " ray states; this frame needs " + std::to_string(section_memory_needed_states) +
                          " (" + std::to_string(section_memory_needed_states * state_bits_ / 8) + " bytes)");
  section_memory_.resize(section_memory_needed_states);
}

// The rays of plane `plane` in section `section`: the section's output columns
// inside the volume, all beams 0 .. Nj-1, as base-plane coordinates.
template <int P>
void Compositor<P>::register_stats(sim::Registry& registry) {
  register_activity(registry);
  registry.add(states_);
  sim::Stats& stats = registry.stats();
  stats.add_counter("compositing.composites", "samples", "samples composited into ray states", &composites);
  stats.add_counter("compositing.move_waits", "cycles",
                    "cycles a group waited for the mover (a ray leaving its entry, or coming back from the section "
                    "memory)",
                    &move_waits);
  stats.add_counter("compositing.moves", "rays",
                    "rays moved out of or into the compositing buffer (finished, to or from the section memory)",
                    &moves);
  stats.add_counter("compositing.pixels_written", "pixels", "finished rays written to the base-plane memory",
                    &pixels_written);
  stats.add_counter("section_memory.writes", "ray states", "ray states written at a section's far edge",
                    &section_memory_writes);
  stats.add_counter("section_memory.reads", "ray states", "ray states read back by the next section",
                    &section_memory_reads);
  stats.add_counter("section_memory.peak_states", "ray states", "most ray states held in the section memory",
                    &section_memory_peak_states);
  stats.add_counter("section_memory.needed_states", "ray states",
                    "what the frame needs the section memory to hold (from the geometry)",
                    &section_memory_needed_states);
}

template <int P>
void Compositor<P>::register_probes(ProbeBuilder& b) const {
  sim::ProbeSet& s = b.signals();
  // Its plane: the group it took in a busy cycle (readable in the cycle of its pop).
  auto plane = [this] {
    if (finishing()) return kFlushPlane;
    const ShadedGroup<P>* g = in_.pops() ? in_.entry(in_.pops() - 1) : nullptr;
    return g ? g->pos.plane : -1;
  };
  b.unit(name(), activity, plane, "no usable group on " + in_.name(), "never");
  s.add_level(name() + ".flushing", 1, "finishing the last section's rays into the base-plane memory",
              [this] { return uint64_t(finishing()); }, rate::kPerPlane);
  s.add_total(name() + ".pixels_written", sim::bits_for(uint64_t(frame_.base_width) * uint64_t(frame_.base_height)),
              "rays finished into the base-plane memory", [this] { return pixels_written; }, rate::kPerPlane);
  // As wide as the SRAM's ports: the lanes' and the mover's.
  s.add_increase(states_.name() + ".reads", sim::bits_for(states_.read_ports()), "ray-state reads this cycle",
                 [this] { return states_.reads(); }, rate::kPerBeam);
  s.add_increase(states_.name() + ".writes", sim::bits_for(states_.write_ports()), "ray-state writes this cycle",
                 [this] { return states_.writes(); }, rate::kPerBeam);
  b.counter("samples", "samples", [this] { return samples; });  // the summary's
}

template <int P>
typename Compositor<P>::Window Compositor<P>::window_of(int section, int plane) const {
  const Section& s = sections_[size_t(section)];
  const PlaneGeometry g = plane_geometry(frame_, plane);
  const int c0 = std::max(s.out_lo, 0), c1 = std::min(s.out_hi, frame_.pdims[0]) - 1;
  return {c0 - g.shift_i, c1 - g.shift_i, -g.shift_j, frame_.pdims[1] - 1 - g.shift_j};
}

// The moves from window `from` to `to` (none: the section ends), in the order
// beams then columns. A ray leaving only in i moves on to the next section,
// unless this is the last; one leaving otherwise is finished. Entering rays
// the previous section spilled come back in the order it spilled them.
template <int P>
void Compositor<P>::plan_transition(const Window& from, const Window* to, bool last_section) {
  if (next_op_ == ops_.size()) {  // all done: reuse the queue's storage
    ops_.clear();
    next_op_ = 0;
  }
  const auto queue = [&](Move m, int u, int v) {
    const size_t s = slot(u, v);
    ops_.push_back({m, u, v, uint32_t(s)});
    ++pending_[s];
  };
  const auto leave = [&](int u, int v, bool onward) { queue(onward ? Move::Spill : Move::Finish, u, v); };
  // Row by row, so a beam's returning ray is queued right after the rays
  // leaving that row, not behind the whole plane's.
  const bool fills = to && section_ > 0;
  const int v_lo = to ? std::min(from.v0, to->v0) : from.v0, v_hi = to ? std::max(from.v1, to->v1) : from.v1;
  for (int v = v_lo; v <= v_hi; ++v) {
    const bool in_from = v >= from.v0 && v <= from.v1, in_to = to && v >= to->v0 && v <= to->v1;
    if (in_from && !in_to) {  // the whole row leaves
      for (int u = from.u0; u <= from.u1; ++u) leave(u, v, false);
      continue;
    }
    if (!in_from || !in_to) continue;
    for (int u = from.u0; u <= std::min(from.u1, to->u0 - 1); ++u) leave(u, v, !last_section);
    for (int u = std::max(from.u0, to->u1 + 1); u <= from.u1; ++u) leave(u, v, !last_section);
    if (!fills) continue;
    for (int u = to->u0; u <= std::min(to->u1, from.u0 - 1); ++u) queue(Move::Fill, u, v);
    for (int u = std::max(to->u0, from.u1 + 1); u <= to->u1; ++u) queue(Move::Fill, u, v);
  }
}

// Called only with moves queued (tick keeps the idle cycles out).
template <int P>
void Compositor<P>::move(int budget) {
  port_bits_ = std::min<int64_t>(port_bits_ + config_.section_memory_bits, state_bits_ + config_.section_memory_bits);
  for (int n = 0; n < budget && next_op_ < ops_.size(); ++n) {
    const Op& op = ops_[next_op_];
    if (op.move != Move::Finish && port_bits_ < state_bits_) break;  // the section memory's port is busy
    const size_t s = op.slot;
    if (written_at_[s] == clock_.now) break;  // written this cycle: its value lands next cycle
    if (op.move != Move::Finish) port_bits_ -= state_bits_;
    const uint64_t t = tag(op.u, op.v);
    VPSIM_CHECK(tags_[s] == 0 || tags_[s] == t);
    if (op.move == Move::Fill) {
      VPSIM_CHECK(tags_[s] == 0 && section_held_ > 0);
      states_.write(s, section_memory_[section_head_]);
      section_head_ = section_entry(1);
      --section_held_;
      written_at_[s] = clock_.now;
      tags_[s] = t;
      ++section_memory_reads;
    } else {
      const ops::RayState r = tags_[s] ? states_.read(s) : ops::RayState{};
      if (tags_[s]) {
        states_.write(s, ops::RayState{});
        written_at_[s] = clock_.now;
      }
      tags_[s] = 0;
      if (op.move == Move::Spill) {
        section_memory_peak_states = std::max<uint64_t>(section_memory_peak_states, ++section_held_);
        VPSIM_CHECK(section_memory_peak_states <= section_memory_needed_states);  // so the ring has room
        section_memory_[section_entry(section_held_ - 1)] = r;
        ++section_memory_writes;
      } else if (op.u >= 0 && op.u < base_.width && op.v >= 0 && op.v < base_.height) {
        base_.pixels[size_t(op.v) * size_t(base_.width) + size_t(op.u)] = ops::finish_ray(frame_, r);
        ++pixels_written;
      } else {
        VPSIM_CHECK(!r.has_previous);  // a ray off the base plane never had a sample
      }
    }
    --pending_[s];
    ++moves;
    ++next_op_;
  }
}

// The plane's window and where its lanes go; the rays leaving the previous
// plane's window are queued for the mover.
template <int P>
void Compositor<P>::start_plane(int section, int plane) {
  const Window to = window_of(section, plane);
  // A new section starts empty: the last one ended by finishing its rays.
  if (section == section_) plan_transition(window_, &to, section_ + 1 == int(sections_.size()));
  section_ = section;
  plane_ = plane;
  window_ = to;
  const PlaneGeometry& pg = registers_.of(frame_, plane);
  origin_u_ = sections_[size_t(section)].col0 - pg.shift_i;
  origin_v_ = -pg.shift_j;
  columns_.resize(size_t(sections_[size_t(section)].columns(P)));
  for (size_t i = 0; i < columns_.size(); ++i) columns_[i] = uint32_t(wrap(origin_u_ + int(i), cw_));
  beam_ = std::numeric_limits<int>::min();  // no beam's row yet
}

template <int P>
bool Compositor<P>::ready(const ShadedGroup<P>& g, const Lanes& l) const {
  if (next_op_ == ops_.size()) return true;  // no move queued
  for (int q = 0; q < P; ++q)
    if (((g.valid >> q) & 1u) && pending_[l.row + l.column[q]]) return false;
  return true;
}

// The golden's per-sample steps (golden/raycaster.cpp render_band), on the
// operands that arrived through the pipeline; K is the frame's path through them.
template <int P>
template <typename Compositor<P>::Kind K>
inline void Compositor<P>::update(ops::RayState& r, const ShadedGroup<P>& g, int q, const ops::Blend& blend) const {
  const float value = g.value[size_t(q)];
  const float previous = r.previous;
  const bool had_previous = r.has_previous;
  r.previous = value;
  r.has_previous = true;
  const float w = g.weight[size_t(q)];
  if (w == 0.0f) return;
  if constexpr (K == Kind::Value) {
    ops::accumulate_value(frame_, r, value);
  } else {
    arith::Rgba c = g.colour[size_t(q)];
    if constexpr (K == Kind::Preintegrated) {
      if (!had_previous) return;  // no segment yet
      c = ops::modulate_and_shade(frame_, ops::classify_preintegrated(frame_, previous, value),
                                  g.gradient[size_t(q)]);
    }
    ops::composite(blend, r, c, w);
  }
}

template <int P>
void Compositor<P>::tick() {
  sim::Fifo<ShadedGroup<P>>& in = in_;
  if (finished_) return;
  bool composited = false;
  if (stalls && stalls->stall()) {
    ++activity.stalled;
  } else if (!in.can_pop()) {  // visible once the shader's latency has passed (the link's)
    ++activity.starved;
  } else if (const ShadedGroup<P>& g = in.front(); g.pos.section == section_ || !finishing_) {
    if (g.pos.section != section_ || g.pos.plane != plane_) start_plane(g.pos.section, g.pos.plane);
    const Lanes l = lanes_of(g.pos);
    if (!ready(g, l)) {
      ++move_waits;
      ++activity.blocked;
    } else {
      composite(g, l);
      composited = true;
      ++activity.busy;
      if (g.pos.plane_last && g.pos.plane == last_plane_) {  // the section's last plane: finish its rays
        plan_transition(window_, nullptr, true);
        mark_written(g, l);
        finishing_ = g.pos.section + 1 == int(sections_.size());
        section_ = -1;
      }
      in.drop();
    }
  }
  if (next_op_ < ops_.size())
    move(composited ? 1 : P);
  else
    port_bits_ = 0;  // the mover idles
  if (finishing_ && next_op_ == ops_.size()) {
    VPSIM_CHECK(section_held_ == 0);  // every spilled ray was read back
    finished_ = true;
  }
}

template <int P>
void Compositor<P>::composite(const ShadedGroup<P>& g, const Lanes& l) {
  switch (kind_) {
    case Kind::Value:
      return composite_lanes<Kind::Value>(g, l);
    case Kind::Alpha:
      return composite_lanes<Kind::Alpha>(g, l);
    case Kind::Preintegrated:
      return composite_lanes<Kind::Preintegrated>(g, l);
  }
}

template <int P>
template <typename Compositor<P>::Kind K>
void Compositor<P>::composite_lanes(const ShadedGroup<P>& g, const Lanes& l) {
  // Copies, so the lanes keep them in registers (the SRAM's stores could alias the originals).
  const uint32_t valid = g.valid;
  const ops::Blend blend = blend_;
#pragma GCC unroll 16  // P lanes: constant offsets into the group and the tables
  for (int q = 0; q < P; ++q) {
    if (!((valid >> q) & 1u)) continue;
    const size_t s = l.row + l.column[q];
    const uint64_t t = l.tag + (uint64_t(q) << 32);
    if (tags_[s] != t) claim(s, t);
    ops::RayState r = states_.read(s);
    ++samples;
    if (r.done) continue;
    update<K>(r, g, q, blend);
    states_.write(s, r);
    ++composites;
  }
}

// Called when the section's last group has queued the finishes of its rays,
// the only moves that can meet an entry the lanes wrote this cycle (a lane's
// entry had none queued, or the group would have waited): the mover must
// leave those entries for the next cycle. The lanes wrote every entry whose
// ray was not done when read (peek: the value the cycle's reads returned).
template <int P>
void Compositor<P>::mark_written(const ShadedGroup<P>& g, const Lanes& l) {
  for (int q = 0; q < P; ++q) {
    const size_t s = l.row + l.column[q];
    if (((g.valid >> q) & 1u) && !states_.peek(s).done) written_at_[s] = clock_.now;
  }
}

// Ray t's first sample in this section: its entry is free.
template <int P>
void Compositor<P>::claim(size_t s, uint64_t t) {
  const int u = int(uint32_t(t >> 32)) - (1 << 30), v = int(uint32_t(t)) - (1 << 30);
  VPSIM_CHECK(tags_[s] == 0 && window_.has(u, v) && s == slot(u, v) && t == tag(u, v));
  tags_[s] = t;
}

template <int P>
void Compositor<P>::bad_group(const GroupPos& pos) {
  ::vpsim::detail::check_failed(__FILE__, __LINE__, "group " + std::to_string(pos.g) + " outside its section");
}

template class Compositor<1>;
template class Compositor<2>;
template class Compositor<4>;
template class Compositor<8>;
template class Compositor<16>;

}  // namespace vpsim::hw
