// What moves between the pipeline stages: groups of P lanes (one per
// pipeline) that advance together, one group per cycle per stage.
//
// P is a template parameter of every group and stage (the chip is built for
// one of kLaneCounts), so a group holds exactly the chip's P lanes: the lane
// loops have a fixed trip count and a group costs one short copy into and out
// of each FIFO, whatever the largest supported P. So is C, whether the groups
// carry pre-classified colours through interpolation and gradient estimation
// (pre-classification only): without them a column group is 4 quantity rows
// rather than 12, and the sample and gradient groups have no colour lanes.
// Lane arrays start on 16-byte boundaries, where the host's FIFO copy reads
// them in whole vector stores.
#pragma once

#include <array>
#include <cstdint>
#include <type_traits>

#include "golden/arith/arith.h"
#include "golden/frame/frame.h"

namespace vpsim::hw {

// The chip's C for a frame: colours travel with the samples only with pre-classification.
inline bool carries_colours(const FrameSetup& f) { return f.order == ClassifyOrder::Pre; }

inline constexpr int kMaxLanes = 16;
inline constexpr int kLaneCounts[] = {1, 2, 4, 8, 16};  // the values of P the chip is built for
// X(P) for every P of kLaneCounts: a stage's .cpp instantiates its template with it.
#define VPSIM_FOR_LANE_COUNTS(X) X(1) X(2) X(4) X(8) X(16)

// Per-voxel-column quantities carried through interpolation, in this order:
// V(t), V(t+1), Dk(t), Dk(t+1) [, RGBA(t), RGBA(t+1) for pre-classification].
inline constexpr int kQuantities = 12;
inline constexpr int kValueQuantities = 4;  // without pre-classification
enum Quantity { kValue0 = 0, kValue1 = 1, kDiffK0 = 2, kDiffK1 = 3, kColour0 = 4, kColour1 = 8 };

// A group's colour lanes: P colours when it carries them (C), else nothing.
struct NoColours {};
template <int P, bool C>
using ColourLanes = std::conditional_t<C, std::array<arith::Rgba, P>, NoColours>;

// Where a group is: section (index in processing order, hwmodel/object_order/sections.h),
// plane, beam j of the sample grid (-1 .. Nj), group g of the beam (lane q
// holds sample-grid column i = section.col0 + g*P + q). 16 bytes, so the lane
// arrays after it start at offset 16 (the base plane's limit of 2^28 pixels
// keeps g below 2^28, kMaxGroups). When a stage's output may be used is the
// link FIFO's latency (sim/fifo.h), not a field of the group.
struct GroupPos {
  int section = 0, plane = 0, j = 0;
  int g : 30 = 0;
  bool beam_last : 1 = false;   // last group of its beam
  bool plane_last : 1 = false;  // last group of its plane
};
static_assert(sizeof(GroupPos) == 16);
inline constexpr int kMaxGroups = (1 << 29) - 1;  // the largest g GroupPos holds

template <int P, bool C>
struct ColumnGroup {  // read from the slice memories, then lerped in i
  static constexpr int kRows = C ? kQuantities : kValueQuantities;  // the quantities carried
  GroupPos pos;
  // [quantity][lane], so that the lerps run over whole lane vectors.
  alignas(16) std::array<std::array<float, P>, kRows> q;
};

template <int P, bool C>
struct SampleGroup {  // interpolated samples of one plane
  GroupPos pos;
  alignas(16) std::array<float, P> value;
  alignas(16) std::array<float, P> grad_k;
  alignas(16) [[no_unique_address]] ColourLanes<P, C> colour;
};

template <int P>
struct BeamValues {  // a group's sample values only: a j-neighbour of the gradient
  alignas(16) std::array<float, P> value;
};

template <int P, bool C>
struct GradientGroup {  // samples with their physical gradients, interior beams only
  GroupPos pos;
  alignas(16) std::array<float, P> value;
  alignas(16) std::array<arith::Vec3f, P> gradient;
  alignas(16) [[no_unique_address]] ColourLanes<P, C> colour;
};

template <int P>
struct ShadedGroup {  // classified and shaded, with visibility, ready to composite
  GroupPos pos;
  uint32_t valid = 0;  // lanes holding a sample inside the volume
  alignas(16) std::array<float, P> value;
  alignas(16) std::array<float, P> weight;          // crop/clip visibility, 0 = dropped
  alignas(16) std::array<arith::Rgba, P> colour;    // shaded (post/pre)
  alignas(16) std::array<arith::Vec3f, P> gradient;  // preintegration shades in the compositor
};

// Storage bits of one lane of a link's group in the frame's number formats:
// the model carries floats, the hardware holds these widths. Interpolation's
// own quantities (the column groups) have no format yet: 32 bits each.
inline unsigned colour_bits(const arith::Formats& f) {
  return unsigned(3 * f.table_rgb.width() + f.table_alpha.width());
}
inline unsigned sample_lane_bits(const arith::Formats& f) {  // value, g_k, colour
  return unsigned(f.sample.width() + f.gradient.width()) + colour_bits(f);
}
inline unsigned gradient_lane_bits(const arith::Formats& f) {  // value, gradient, colour
  return unsigned(f.sample.width() + 3 * f.gradient.width()) + colour_bits(f);
}
inline unsigned shaded_lane_bits(const arith::Formats& f) {  // value, clip weight (32), colour, gradient
  return unsigned(f.sample.width() + 32 + 3 * f.gradient.width()) + colour_bits(f);
}

// Without colours a group holds only what is used (P = 4: 80, 48, 80 bytes).
static_assert(sizeof(ColumnGroup<4, false>) == 80 && sizeof(SampleGroup<4, false>) == 48 &&
              sizeof(GradientGroup<4, false>) == 80);

}  // namespace vpsim::hw
