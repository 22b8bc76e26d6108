#include "hwmodel/object_order/interpolation.h"

#include <algorithm>

#include "golden/input/errors.h"
#include "hwmodel/object_order/group_probes.h"

namespace vpsim::hw {
namespace {

int clamp_slice(const FrameSetup& f, int t) { return std::clamp(t, 0, f.pdims[2] - 1); }

}  // namespace

// ---- Sequencer ------------------------------------------------------------

template <int P, bool C>
Sequencer<P, C>::Sequencer(const sim::Clock& clock, const FrameSetup& frame, SliceMemory& slices, SliceLoader& loader,
                           const std::vector<int>& plane_order, int sections, uint32_t voxel_max, LinkTiming link)
    : Stage(clock, "interp.sequencer"), frame_(frame), groups_(slices.groups_per_beam()), sections_(sections),
      slices_(slices), loader_(loader), planes_(plane_order),
      out_(clock, "link.columns", link.depth(), unsigned(32 * P * ColumnGroup<P, C>::kRows), unsigned(link.latency)) {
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
void Sequencer<P, C>::register_stats(sim::Registry& registry) {
  register_activity(registry);
  registry.add(out_);
  registry.add_unit(name(), [this] { return std::string(done() ? "done" : "running"); });
}

template <int P, bool C>
void Sequencer<P, C>::register_probes(ProbeBuilder& b) const {
  const PositionWidths w(frame_, groups_, P);
  sim::ProbeSet& s = b.signals();
  const std::string& n = name();
  b.unit(n, activity, newest_plane(out_), "waiting for the plane's slices (voxels not on chip)", out_.name() + " full");
  s.add_signed(n + ".section", sim::signed_bits_for(uint64_t(sections_)),
               "section being issued (index in processing order; the section count when done)",
               [this] { return section(); }, rate::kPerPlane);
  s.add_signed(n + ".plane", w.plane, "sample plane being issued (-1: done)", [this] { return plane(); },
               rate::kPerPlane);
  s.add_signed(n + ".slice", w.slice, "voxel slice t of that plane (-1: done)",
               [this] { return plane() < 0 ? -1 : frame_.slice_of(plane()); }, rate::kPerPlane);
  s.add_signed(n + ".beam", w.beam, "beam j to issue next (-1 .. Nj)", [this] { return beam(); }, rate::kPerBeam);
  s.add_signed(n + ".group", w.group, "group g to issue next", [this] { return group(); }, rate::kEveryCycle);
  s.add_level(n + ".planes_done", sim::bits_for(uint64_t(frame_.planes) * uint64_t(sections_)),
              "planes issued completely, over all sections", [this] { return uint64_t(planes_read()); },
              rate::kPerPlane);
  add_link<P>(b, out_, frame_, w);
}

template <int P, bool C>
void Sequencer<P, C>::tick() {
  sim::Fifo<ColumnGroup<P, C>>& out = out_;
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
InterpolateI<P, C>::InterpolateI(const sim::Clock& clock, const FrameSetup& frame, int groups, sim::Fifo<Group>& in,
                                 LinkTiming link)
    : Stage(clock, "interp.lerp_i"), frame_(frame), groups_(groups), in_(in),
      out_(clock, "link.lerped_i", link.depth(), unsigned(32 * P * Group::kRows), unsigned(link.latency)) {}

template <int P, bool C>
void InterpolateI<P, C>::register_stats(sim::Registry& registry) {
  register_activity(registry);
  registry.add(out_);
}

template <int P, bool C>
void InterpolateI<P, C>::register_probes(ProbeBuilder& b) const {
  b.unit(name(), activity, newest_plane(out_), "no usable group on " + in_.name(), out_.name() + " full");
  add_link<P>(b, out_, frame_, PositionWidths(frame_, groups_, P));
}

template <int P, bool C>
void InterpolateI<P, C>::tick() {
  sim::Fifo<Group>& in = in_;
  sim::Fifo<Group>& out = out_;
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
InterpolateJK<P, C>::InterpolateJK(const sim::Clock& clock, const FrameSetup& frame, int groups,
                                   sim::Fifo<ColumnGroup<P, C>>& in, LinkTiming link)
    : Stage(clock, "interp.lerp_jk"), frame_(frame), in_(in),
      out_(clock, "link.samples", link.depth(), unsigned(P) * sample_lane_bits(frame.formats), unsigned(link.latency)),
      beam_(clock, "interp.beam_fifo", size_t(groups) + 1, unsigned(32 * ColumnGroup<P, C>::kRows * P)) {}

template <int P, bool C>
void InterpolateJK<P, C>::register_stats(sim::Registry& registry) {
  register_activity(registry);
  registry.add(out_);
  registry.add(beam_);
}

template <int P, bool C>
void InterpolateJK<P, C>::register_probes(ProbeBuilder& b) const {
  const PositionWidths w(frame_, int(beam_.capacity()) - 1, P);  // the beam FIFO holds a beam's groups + 1
  // It always pushes into its beam FIFO when it takes a group.
  b.unit(name(), activity, newest_plane(beam_), "no usable group on " + in_.name(),
         out_.name() + " or the beam FIFO full (or the beam FIFO empty while draining)");
  b.fifo(beam_);
  add_head(b.signals(), beam_, w);
  add_link<P>(b, out_, frame_, w);
}

template <int P, bool C>
inline void InterpolateJK<P, C>::sample(const ColumnGroup<P, C>& lo, const ColumnGroup<P, C>& hi,
                                        SampleGroup<P, C>& s) {
  const PlaneGeometry& g = plane_.of(frame_, lo.pos.plane);
  s.pos = lo.pos;
  decltype(lo.q) b;  // lerped in j
  for (size_t k = 0; k < b.size(); ++k) b[k] = arith::lerp_lanes(lo.q[k], hi.q[k], g.wj);
  s.value = arith::between_slices(b[kValue0], b[kValue1], g.wk);
  if (!frame_.formats.sample.binary32()) [[unlikely]]
    for (float& x : s.value) x = ops::sample_value(frame_, x);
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
void InterpolateJK<P, C>::tick() {
  sim::Fifo<ColumnGroup<P, C>>& in = in_;
  sim::Fifo<SampleGroup<P, C>>& out = out_;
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

// For every P the chip is built for (kLaneCounts), with and without colours.
#define VPSIM_INSTANTIATE(P) \
  template class Sequencer<P, false>; template class Sequencer<P, true>; \
  template class InterpolateI<P, false>; template class InterpolateI<P, true>; \
  template class InterpolateJK<P, false>; template class InterpolateJK<P, true>;
VPSIM_FOR_LANE_COUNTS(VPSIM_INSTANTIATE)
#undef VPSIM_INSTANTIATE

}  // namespace vpsim::hw
