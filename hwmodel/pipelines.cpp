#include "hwmodel/pipelines.h"

#include <algorithm>

#include "golden/input/errors.h"

namespace vpsim::hw {
namespace {

int clamp_slice(const FrameSetup& f, int t) { return std::clamp(t, 0, f.pdims[2] - 1); }

bool take_stall(std::optional<sim::StallInjector>& s, Activity& a) {
  if (s && s->stall()) {
    ++a.stalled;
    return true;
  }
  return false;
}

}  // namespace

// ---- Sequencer ------------------------------------------------------------

template <int P, bool C>
Sequencer<P, C>::Sequencer(const FrameSetup& frame, SliceMemory& slices, SliceLoader& loader,
                        const std::vector<int>& plane_order, int sections, uint32_t voxel_max)
    : frame_(frame), groups_(slices.groups_per_beam()), sections_(sections),
      slices_(slices), loader_(loader), planes_(plane_order) {
  VPSIM_CHECK_EQ(slices.pipelines(), P);
  VPSIM_CHECK_LE(groups_, kMaxGroups);
  VPSIM_CHECK_EQ(C, carries_colours(frame));
  if constexpr (C) colour_of_voxel_ = ops::voxel_colour_table(frame, voxel_max);
}

template <int P, bool C>
int Sequencer<P, C>::needed_entry(int section, int plane) const {
  const int t = frame_.slice_of(plane);
  int n = 1 << 30;
  for (int d = -1; d <= 2; ++d) n = std::min(n, loader_.entry(section, clamp_slice(frame_, t + d)));
  return n;
}

template <int P, bool C>
void Sequencer<P, C>::tick(sim::Fifo<ColumnGroup<P, C>>& out) {
  if (done() || take_stall(stalls, activity)) return;
  if (!out.can_push()) {
    ++activity.blocked;
    return;
  }
  const int p = planes_[size_t(plane_index_)];
  if (on_chip_ != planes_read()) {
    // The plane's four slices; once on chip they stay until the plane is done.
    const int t = frame_.slice_of(p);
    const int ts[4] = {clamp_slice(frame_, t - 1), t, clamp_slice(frame_, t + 1), clamp_slice(frame_, t + 2)};
    int n[4];
    for (int s = 0; s < 4; ++s)
      if (!loader_.complete(n[s] = loader_.entry(section_, ts[s]))) {
        ++activity.starved;  // waiting for voxels
        return;
      }
    for (int s = 0; s < 4; ++s) slots_of_plane_[s] = loader_.slot_of(n[s]);
    on_chip_ = planes_read();
  }
  const int nj = frame_.pdims[1];
  ColumnGroup<P, C>& c = out.push_slot();
  c.pos = {section_, p, j_, g_, g_ == groups_ - 1, g_ == groups_ - 1 && j_ == nj};
  uint16_t v[4][P];  // per slice t-1 .. t+2: lane q's voxel of column col0 + g*P + q
  slices_.read_groups(g_, j_, slots_of_plane_, v);
  // Each voxel converted once, as whole lane vectors (a local, so no store aliases them).
  std::array<std::array<float, P>, 4> f;
  for (size_t s = 0; s < 4; ++s)
    for (size_t q = 0; q < P; ++q) f[s][q] = float(v[s][q]);
  auto& x = c.q;
  x[kValue0] = f[1];
  x[kValue1] = f[2];
  for (size_t q = 0; q < P; ++q) {
    x[kDiffK0][q] = arith::central_difference(f[0][q], f[2][q]);
    x[kDiffK1][q] = arith::central_difference(f[1][q], f[3][q]);
  }
  if constexpr (C)
    for (int q = 0; q < P; ++q) {
      const arith::Rgba& a = colour_of_voxel_[v[1][q]];
      const arith::Rgba& b = colour_of_voxel_[v[2][q]];
      const float ca[4] = {a.r, a.g, a.b, a.a}, cb[4] = {b.r, b.g, b.b, b.a};
      for (int k = 0; k < 4; ++k) {
        x[size_t(kColour0 + k)][size_t(q)] = ca[k];
        x[size_t(kColour1 + k)][size_t(q)] = cb[k];
      }
    }
  ++activity.busy;
  if (++g_ < groups_) return;
  g_ = 0;
  if (++j_ <= nj) return;
  j_ = -1;
  if (++plane_index_ == int(planes_.size())) {
    plane_index_ = 0;
    ++section_;
  }
  loader_.release_before(done() ? 1 << 30 : needed_entry(section_, planes_[size_t(plane_index_)]));
}

// ---- InterpolateI ---------------------------------------------------------

template <int P, bool C>
inline void InterpolateI<P, C>::lerp_i(const Group& c, const Group* next, Group& o) {
  const float wi = plane_.of(frame_, c.pos.plane).wi;
  o.pos = c.pos;
  // Column i+1: the next lane; for the last lane the next group's first
  // (over the ring), or at the end of a beam the column itself (edge copies).
  const Group& edge = next ? *next : c;
  const size_t edge_lane = next ? 0 : P - 1;
  decltype(o.q) r;  // local, so that no store can alias a load
  for (size_t k = 0; k < Group::kRows; ++k) {
    const auto& a = c.q[k];
    std::array<float, P> b;
    for (size_t q = 0; q + 1 < P; ++q) b[q] = a[q + 1];
    b[P - 1] = edge.q[k][edge_lane];
    r[k] = arith::lerp_lanes(a, b, wi);
  }
  o.q = r;
}

template <int P, bool C>
void InterpolateI<P, C>::tick(sim::Fifo<Group>& in, sim::Fifo<Group>& out) {
  if (take_stall(stalls, activity)) return;
  const Group* next = in.visible();
  if (holding_) {
    const bool last = held_.pos.beam_last;
    if (!last && !next) {
      ++activity.starved;
      return;
    }
    Group* o = out.try_push_slot();
    if (!o) {
      ++activity.blocked;
      return;
    }
    lerp_i(held_, last ? nullptr : next, *o);
    ++activity.busy;
    holding_ = false;
  } else if (!next) {
    ++activity.starved;
    return;
  }
  if (next) {
    held_ = *next;
    in.drop(*next);
    holding_ = true;
  }
}

// ---- InterpolateJK --------------------------------------------------------

template <int P, bool C>
InterpolateJK<P, C>::InterpolateJK(const sim::Clock& clock, const FrameSetup& frame, int groups)
    : frame_(frame), beam_(clock, "interp.beam_fifo", size_t(groups) + 1, unsigned(32 * ColumnGroup<P, C>::kRows * P)) {}

template <int P, bool C>
inline void InterpolateJK<P, C>::sample(const ColumnGroup<P, C>& lo, const ColumnGroup<P, C>& hi,
                                        SampleGroup<P, C>& s) {
  const PlaneGeometry& g = plane_.of(frame_, lo.pos.plane);
  s.pos = lo.pos;
  decltype(lo.q) b;  // lerped in j
  for (size_t k = 0; k < b.size(); ++k) b[k] = arith::lerp_lanes(lo.q[k], hi.q[k], g.wj);
  s.value = arith::between_slices(b[kValue0], b[kValue1], g.wk);
  s.grad_k = arith::between_slices(b[kDiffK0], b[kDiffK1], g.wk);
  if constexpr (C)
    for (int q = 0; q < P; ++q) {
      const auto colour = [&](int k0) {
        return arith::Rgba{b[size_t(k0)][size_t(q)], b[size_t(k0 + 1)][size_t(q)], b[size_t(k0 + 2)][size_t(q)],
                           b[size_t(k0 + 3)][size_t(q)]};
      };
      s.colour[size_t(q)] = arith::between_slices(colour(kColour0), colour(kColour1), g.wk);
    }
}

template <int P, bool C>
void InterpolateJK<P, C>::tick(sim::Fifo<ColumnGroup<P, C>>& in, sim::Fifo<SampleGroup<P, C>>& out) {
  if (take_stall(stalls, activity)) return;
  if (draining_) {  // beam Nj: its neighbour beyond is itself (edge copies)
    const ColumnGroup<P, C>* a = beam_.visible();
    SampleGroup<P, C>* o = a ? out.try_push_slot() : nullptr;
    if (!o) {
      ++activity.blocked;
      return;
    }
    sample(*a, *a, *o);
    if (a->pos.beam_last) draining_ = false;
    beam_.drop(*a);
    ++activity.busy;
    return;
  }
  const ColumnGroup<P, C>* input = in.visible();
  if (!input) {
    ++activity.starved;
    return;
  }
  const ColumnGroup<P, C>& a = *input;
  // Beams 0 .. Nj lerp against the beam before (beam -1 only fills the beam FIFO).
  SampleGroup<P, C>* o = nullptr;
  if (!beam_.can_push() || (a.pos.j >= 0 && !(o = out.try_push_slot()))) {
    ++activity.blocked;
    return;
  }
  if (o) {
    const ColumnGroup<P, C>* lo = beam_.visible();
    VPSIM_CHECK(lo != nullptr);
    sample(*lo, a, *o);
    beam_.drop(*lo);
  }
  draining_ = a.pos.plane_last;
  beam_.push(a);  // straight from the input slot: one copy
  in.drop(a);
  ++activity.busy;
}

// ---- Gradient -------------------------------------------------------------

template <int P, bool C>
Gradient<P, C>::Gradient(const sim::Clock& clock, const FrameSetup& frame, int groups)
    : frame_(frame), gradients_(ops::needs_gradient(frame)),
      beam1_(clock, "gradient.beam_fifo1", size_t(groups) + 1, unsigned(64 * P)),
      beam2_(clock, "gradient.beam_fifo2", size_t(groups) + 1, unsigned(64 * P)) {}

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
void Gradient<P, C>::tick(sim::Fifo<SampleGroup<P, C>>& in, sim::Fifo<GradientGroup<P, C>>& out) {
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

// ---- Shader ---------------------------------------------------------------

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
void Shader<P, C>::tick(sim::Fifo<GradientGroup<P, C>>& in, sim::Fifo<ShadedGroup<P>>& out) {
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
  shaded += classified;
  in.drop(g);
  ++activity.busy;
}

// Every stage for every P the chip is built for (kLaneCounts), with and without colours.
#define VPSIM_STAGES_FOR(P)                                                                 \
  template class Sequencer<P, false>;     template class Sequencer<P, true>;     \
  template class InterpolateI<P, false>;  template class InterpolateI<P, true>;  \
  template class InterpolateJK<P, false>; template class InterpolateJK<P, true>; \
  template class Gradient<P, false>;      template class Gradient<P, true>;      \
  template class Shader<P, false>;        template class Shader<P, true>;
VPSIM_STAGES_FOR(1)
VPSIM_STAGES_FOR(2)
VPSIM_STAGES_FOR(4)
VPSIM_STAGES_FOR(8)
VPSIM_STAGES_FOR(16)
#undef VPSIM_STAGES_FOR

}  // namespace vpsim::hw
