// What moves between the pipeline stages: groups of P lanes (one per
// pipeline) that advance together, one group per cycle per stage.
#pragma once

#include <array>
#include <cstdint>

#include "golden/arith.h"

namespace vpsim::hw {

inline constexpr int kMaxLanes = 16;

// Per-voxel-column quantities carried through interpolation, in this order:
// V(t), V(t+1), Dk(t), Dk(t+1) [, RGBA(t), RGBA(t+1) for pre-classification].
inline constexpr int kQuantities = 12;
enum Quantity { kValue0 = 0, kValue1 = 1, kDiffK0 = 2, kDiffK1 = 3, kColour0 = 4, kColour1 = 8 };

// Where a group is: plane, beam j of the sample grid (-1 .. Nj), group g of the
// beam (lane q holds sample-grid column i = -1 + g*P + q).
struct GroupPos {
  int plane = 0, j = 0, g = 0;
  bool beam_last = false;   // last group of its beam
  bool plane_last = false;  // last group of its plane
  uint64_t ready = 0;       // first cycle the next stage may use it (stage latency)
};

struct ColumnGroup {  // read from the slice memories, then lerped in i
  GroupPos pos;
  std::array<std::array<float, kQuantities>, kMaxLanes> q;
};

struct SampleGroup {  // interpolated samples of one plane
  GroupPos pos;
  std::array<float, kMaxLanes> value;
  std::array<float, kMaxLanes> grad_k;
  std::array<arith::Rgba, kMaxLanes> colour;  // pre-classification only
};

struct GradientGroup {  // samples with their physical gradients, interior beams only
  GroupPos pos;
  std::array<float, kMaxLanes> value;
  std::array<arith::Vec3f, kMaxLanes> gradient;
  std::array<arith::Rgba, kMaxLanes> colour;
};

struct ShadedGroup {  // classified and shaded, with visibility, ready to composite
  GroupPos pos;
  uint32_t valid = 0;  // lanes holding a sample inside the volume
  std::array<float, kMaxLanes> value;
  std::array<float, kMaxLanes> weight;        // crop/clip visibility, 0 = dropped
  std::array<arith::Rgba, kMaxLanes> colour;  // shaded (post/pre)
  std::array<arith::Vec3f, kMaxLanes> gradient;  // preintegration shades in the compositor
};

}  // namespace vpsim::hw
