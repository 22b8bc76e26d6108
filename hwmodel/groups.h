// What moves between the pipeline stages: groups of P lanes (one per
// pipeline) that advance together, one group per cycle per stage.
//
// P is a template parameter of every group and stage (the chip is built for
// one of kLaneCounts), so a group holds exactly the chip's P lanes: the lane
// loops have a fixed trip count and a group costs one short copy into and out
// of each FIFO, whatever the largest supported P. Quantities a frame does not
// use, such as the colours without pre-classification, are 0: each unit builds
// its groups in a buffer of its own, zeroed once, and writes only the
// quantities in use. Lane arrays start on 16-byte boundaries, where the host's
// FIFO copy reads them in whole vector stores.
#pragma once

#include <array>
#include <cstdint>

#include "golden/arith.h"

namespace vpsim::hw {

inline constexpr int kMaxLanes = 16;
inline constexpr int kLaneCounts[] = {1, 2, 4, 8, 16};  // the values of P the chip is built for

// Per-voxel-column quantities carried through interpolation, in this order:
// V(t), V(t+1), Dk(t), Dk(t+1) [, RGBA(t), RGBA(t+1) for pre-classification].
inline constexpr int kQuantities = 12;
inline constexpr int kValueQuantities = 4;  // without pre-classification
enum Quantity { kValue0 = 0, kValue1 = 1, kDiffK0 = 2, kDiffK1 = 3, kColour0 = 4, kColour1 = 8 };

// Where a group is: section (index in processing order, hwmodel/sections.h),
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

template <int P>
struct ColumnGroup {  // read from the slice memories, then lerped in i
  GroupPos pos;
  // [quantity][lane], so that the lerps run over whole lane vectors.
  alignas(16) std::array<std::array<float, P>, kQuantities> q;
};

template <int P>
struct SampleGroup {  // interpolated samples of one plane
  GroupPos pos;
  alignas(16) std::array<float, P> value;
  alignas(16) std::array<float, P> grad_k;
  alignas(16) std::array<arith::Rgba, P> colour;  // pre-classification only
};

template <int P>
struct BeamValues {  // a group's sample values only: a j-neighbour of the gradient
  alignas(16) std::array<float, P> value;
};

template <int P>
struct GradientGroup {  // samples with their physical gradients, interior beams only
  GroupPos pos;
  alignas(16) std::array<float, P> value;
  alignas(16) std::array<arith::Vec3f, P> gradient;
  alignas(16) std::array<arith::Rgba, P> colour;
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

}  // namespace vpsim::hw
