#include "hwmodel/pipelines.h"

#include <algorithm>

#include "golden/errors.h"

namespace vpsim::hw {
namespace {

int clamp_slice(const FrameSetup& f, int t) { return std::clamp(t, 0, f.pdims[2] - 1); }

// The plane registers of the group's plane, recomputed only when the plane changes.
class GeometryCache {
 public:
  const PlaneGeometry& of(const FrameSetup& f, int plane) {
    if (plane != plane_) {
      geometry_ = plane_geometry(f, plane);
      plane_ = plane;
    }
    return geometry_;
  }

 private:
  int plane_ = -1;
  PlaneGeometry geometry_;
};

bool take_stall(std::optional<sim::StallInjector>& s, Activity& a) {
  if (s && s->stall()) {
    ++a.stalled;
    return true;
  }
  return false;
}

}  // namespace

// ---- Sequencer ------------------------------------------------------------

Sequencer::Sequencer(const sim::Clock& clock, const FrameSetup& frame, int pipelines, SliceMemory& slices,
                     SliceLoader& loader, const std::vector<int>& plane_order, const std::vector<int>& slice_seq,
                     int latency, uint32_t voxel_max)
    : clock_(clock), frame_(frame), P_(pipelines), groups_(slices.groups_per_beam()), latency_(latency),
      slices_(slices), loader_(loader), planes_(plane_order), slice_seq_(slice_seq) {
  nq_ = frame.order == ClassifyOrder::Pre ? kQuantities : 4;
  if (frame.order == ClassifyOrder::Pre) colour_of_voxel_ = ops::voxel_colour_table(frame, voxel_max);
}

int Sequencer::needed_seq(int plane) const {
  const int t = frame_.slice_of(plane);
  int n = 1 << 30;
  for (int d = -1; d <= 2; ++d) n = std::min(n, slice_seq_[size_t(clamp_slice(frame_, t + d))]);
  return n;
}

void Sequencer::tick(sim::Fifo<ColumnGroup>& out) {
  if (done() || take_stall(stalls, activity)) return;
  if (!out.can_push()) {
    ++activity.blocked;
    return;
  }
  const int p = planes_[size_t(plane_index_)];
  const int t = frame_.slice_of(p);
  const int ts[4] = {clamp_slice(frame_, t - 1), t, clamp_slice(frame_, t + 1), clamp_slice(frame_, t + 2)};
  for (int s : ts)
    if (!loader_.complete(s)) {
      ++activity.starved;  // waiting for voxels
      return;
    }
  const int nj = frame_.pdims[1];
  ColumnGroup c;
  c.pos = {p, j_, g_, g_ == groups_ - 1, g_ == groups_ - 1 && j_ == nj, clock_.now + uint64_t(latency_)};
  for (int q = 0; q < P_; ++q) {
    const int i = -1 + g_ * P_ + q;
    uint16_t v[4];
    for (int s = 0; s < 4; ++s) v[s] = slices_.read(i, j_, ts[s]);
    auto& x = c.q[size_t(q)];
    x[kValue0] = float(v[1]);
    x[kValue1] = float(v[2]);
    x[kDiffK0] = arith::central_difference(float(v[0]), float(v[2]));
    x[kDiffK1] = arith::central_difference(float(v[1]), float(v[3]));
    if (nq_ == kQuantities) {
      const arith::Rgba a = colour_of_voxel_[v[1]], b = colour_of_voxel_[v[2]];
      const float ca[4] = {a.r, a.g, a.b, a.a}, cb[4] = {b.r, b.g, b.b, b.a};
      for (int k = 0; k < 4; ++k) {
        x[size_t(kColour0 + k)] = ca[k];
        x[size_t(kColour1 + k)] = cb[k];
      }
    }
  }
  out.push(c);
  ++activity.busy;
  if (++g_ < groups_) return;
  g_ = 0;
  if (++j_ <= nj) return;
  j_ = -1;
  ++plane_index_;
  loader_.release_before(done() ? int(slice_seq_.size()) : needed_seq(planes_[size_t(plane_index_)]));
}

// ---- InterpolateI ---------------------------------------------------------

ColumnGroup InterpolateI::lerp_i(const ColumnGroup& c, const ColumnGroup* next) const {
  const float wi = plane_geometry(frame_, c.pos.plane).wi;
  ColumnGroup o;
  o.pos = c.pos;
  o.pos.ready = clock_.now + uint64_t(latency_);
  for (int q = 0; q < P_; ++q) {
    // Column i+1: the next lane; for the last lane the next group's first
    // (over the ring), or at the end of a beam the column itself (edge copies).
    const auto& nb = q + 1 < P_ ? c.q[size_t(q + 1)] : (next ? next->q[0] : c.q[size_t(q)]);
    for (int k = 0; k < nq_; ++k) o.q[size_t(q)][size_t(k)] = arith::lerp(c.q[size_t(q)][size_t(k)], nb[size_t(k)], wi);
  }
  return o;
}

void InterpolateI::tick(sim::Fifo<ColumnGroup>& in, sim::Fifo<ColumnGroup>& out) {
  if (take_stall(stalls, activity)) return;
  const bool have_next = usable(in, clock_.now);
  if (held_) {
    const bool last = held_->pos.beam_last;
    if (!last && !have_next) {
      ++activity.starved;
      return;
    }
    if (!out.can_push()) {
      ++activity.blocked;
      return;
    }
    out.push(lerp_i(*held_, last ? nullptr : &in.front()));
    ++activity.busy;
    held_.reset();
  } else if (!have_next) {
    ++activity.starved;
    return;
  }
  if (usable(in, clock_.now)) held_ = in.pop();
}

// ---- InterpolateJK --------------------------------------------------------

InterpolateJK::InterpolateJK(const sim::Clock& clock, const FrameSetup& frame, int pipelines, int groups,
                             int quantities, int latency)
    : clock_(clock), frame_(frame), P_(pipelines), nq_(quantities), latency_(latency),
      beam_(clock, "interp.beam_fifo", size_t(groups) + 1, unsigned(32 * quantities * pipelines)) {}

SampleGroup InterpolateJK::sample(const ColumnGroup& lo, const ColumnGroup& hi) const {
  const PlaneGeometry g = plane_geometry(frame_, lo.pos.plane);
  SampleGroup s;
  s.pos = lo.pos;
  s.pos.ready = clock_.now + uint64_t(latency_);
  for (int q = 0; q < P_; ++q) {
    float b[kQuantities] = {};
    for (int k = 0; k < nq_; ++k) b[k] = arith::lerp(lo.q[size_t(q)][size_t(k)], hi.q[size_t(q)][size_t(k)], g.wj);
    s.value[size_t(q)] = arith::between_slices(b[kValue0], b[kValue1], g.wk);
    s.grad_k[size_t(q)] = arith::between_slices(b[kDiffK0], b[kDiffK1], g.wk);
    if (nq_ == kQuantities)
      s.colour[size_t(q)] =
          arith::between_slices(arith::Rgba{b[kColour0], b[kColour0 + 1], b[kColour0 + 2], b[kColour0 + 3]},
                                arith::Rgba{b[kColour1], b[kColour1 + 1], b[kColour1 + 2], b[kColour1 + 3]}, g.wk);
  }
  return s;
}

void InterpolateJK::tick(sim::Fifo<ColumnGroup>& in, sim::Fifo<SampleGroup>& out) {
  if (take_stall(stalls, activity)) return;
  if (draining_) {  // beam Nj: its neighbour beyond is itself (edge copies)
    if (!out.can_push() || !beam_.can_pop()) {
      ++activity.blocked;
      return;
    }
    const ColumnGroup a = beam_.pop();
    out.push(sample(a, a));
    ++activity.busy;
    if (a.pos.beam_last) draining_ = false;
    return;
  }
  if (!usable(in, clock_.now)) {
    ++activity.starved;
    return;
  }
  const ColumnGroup& a = in.front();
  if (!beam_.can_push() || (a.pos.j >= 0 && !out.can_push())) {
    ++activity.blocked;
    return;
  }
  if (a.pos.j >= 0) {
    VPSIM_CHECK(beam_.can_pop());
    out.push(sample(beam_.pop(), a));
  }
  draining_ = a.pos.plane_last;
  beam_.push(in.pop());
  ++activity.busy;
}

// ---- Gradient -------------------------------------------------------------

Gradient::Gradient(const sim::Clock& clock, const FrameSetup& frame, int pipelines, int groups, int latency)
    : clock_(clock), frame_(frame), P_(pipelines), latency_(latency), gradients_(ops::needs_gradient(frame)),
      beam1_(clock, "gradient.beam_fifo1", size_t(groups) + 1, unsigned(64 * pipelines)),
      beam2_(clock, "gradient.beam_fifo2", size_t(groups) + 1, unsigned(64 * pipelines)) {}

GradientGroup Gradient::finish(const Triple& t, const SampleGroup* prev, const SampleGroup* next) const {
  GradientGroup o;
  o.pos = t.centre.pos;
  o.pos.ready = clock_.now + uint64_t(latency_);
  // Beams -1 and Nj only served as neighbours: the plane ends with beam Nj-1.
  o.pos.plane_last = o.pos.beam_last && o.pos.j == frame_.pdims[1] - 1;
  o.value = t.centre.value;
  o.colour = t.centre.colour;
  if (!gradients_) return o;
  const auto& s = t.centre.value;
  for (int q = 0; q < P_; ++q) {
    // Neighbours in i: the lanes beside, across group boundaries over the ring.
    // A missing one belongs to a halo column, whose gradient is never used.
    const float left = q > 0 ? s[size_t(q - 1)] : (prev ? prev->value[size_t(P_ - 1)] : s[size_t(q)]);
    const float right = q + 1 < P_ ? s[size_t(q + 1)] : (next ? next->value[0] : s[size_t(q)]);
    const float gi = arith::central_difference(left, right);
    const float gj = arith::central_difference(t.below.value[size_t(q)], t.above.value[size_t(q)]);
    o.gradient[size_t(q)] = arith::physical_gradient(gi, gj, t.centre.grad_k[size_t(q)], frame_.inv_spacing);
  }
  return o;
}

void Gradient::tick(sim::Fifo<SampleGroup>& in, sim::Fifo<GradientGroup>& out) {
  if (take_stall(stalls, activity)) return;
  if (held_ && held_->centre.pos.beam_last) {  // the beam's last group needs no right neighbour
    if (!out.can_push()) {
      ++activity.blocked;
      return;
    }
    out.push(finish(*held_, prev_centre_ ? &*prev_centre_ : nullptr, nullptr));
    held_.reset();
    prev_centre_.reset();
    ++activity.busy;
    return;
  }
  if (drain_ > 0) {  // the plane's last two beams were only neighbours
    if (!beam1_.can_pop() || !beam2_.can_pop()) {
      ++activity.blocked;
      return;
    }
    beam1_.pop();
    beam2_.pop();
    --drain_;
    ++activity.busy;
    return;
  }
  if (!usable(in, clock_.now)) {
    ++activity.starved;
    return;
  }
  const int j = in.front().pos.j;
  if (j == -1) {
    if (!beam1_.can_push()) {
      ++activity.blocked;
      return;
    }
    beam1_.push(in.pop());
  } else if (j == 0) {
    if (!beam1_.can_push() || !beam2_.can_push() || !beam1_.can_pop()) {
      ++activity.blocked;
      return;
    }
    beam2_.push(beam1_.pop());
    beam1_.push(in.pop());
  } else {
    if (!beam1_.can_push() || !beam2_.can_push() || !beam1_.can_pop() || !beam2_.can_pop() ||
        (held_ && !out.can_push())) {
      ++activity.blocked;
      return;
    }
    Triple t{beam2_.pop(), beam1_.pop(), in.front()};
    beam2_.push(t.centre);
    const bool plane_last = in.front().pos.plane_last;
    beam1_.push(in.pop());
    if (held_) {
      out.push(finish(*held_, prev_centre_ ? &*prev_centre_ : nullptr, &t.centre));
      prev_centre_ = held_->centre;
    }
    held_ = std::move(t);
    if (plane_last) drain_ = int(beam1_.capacity()) - 1;
  }
  ++activity.busy;
}

// ---- Shader ---------------------------------------------------------------

void Shader::tick(sim::Fifo<GradientGroup>& in, sim::Fifo<ShadedGroup>& out) {
  if (take_stall(stalls, activity)) return;
  if (!usable(in, clock_.now)) {
    ++activity.starved;
    return;
  }
  if (!out.can_push()) {
    ++activity.blocked;
    return;
  }
  const GradientGroup g = in.pop();
  const PlaneGeometry pg = plane_geometry(frame_, g.pos.plane);
  ShadedGroup o;
  o.pos = g.pos;
  o.pos.ready = clock_.now + uint64_t(latency_);
  const int v = g.pos.j - pg.shift_j;
  const bool alpha = ops::alpha_mode(frame_.mode) && frame_.order != ClassifyOrder::Preintegrated;
  if (v >= pg.v_lo && v <= pg.v_hi) {
    for (int q = 0; q < P_; ++q) {
      const int u = -1 + g.pos.g * P_ + q - pg.shift_i;
      if (u < pg.u_lo || u > pg.u_hi) continue;
      o.valid |= 1u << q;
      const float w = ops::visibility(frame_, pg.pos_i(u), pg.pos_j(v), pg.pos_k);
      o.weight[size_t(q)] = w;
      o.value[size_t(q)] = g.value[size_t(q)];
      o.gradient[size_t(q)] = g.gradient[size_t(q)];
      if (!alpha || w == 0.0f) continue;
      const arith::Rgba c =
          frame_.order == ClassifyOrder::Post ? ops::classify_post(frame_, g.value[size_t(q)]) : g.colour[size_t(q)];
      o.colour[size_t(q)] = ops::modulate_and_shade(frame_, c, g.gradient[size_t(q)]);
      ++lut_reads;
      ++shaded;
    }
  }
  out.push(o);
  ++activity.busy;
}

}  // namespace vpsim::hw
