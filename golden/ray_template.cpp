// Ray templates: the voxelised ray (0, 0) in the frame's fixed-point geometry.
#include "golden/ray_template.h"

#include "golden/input/errors.h"

namespace vpsim {

std::array<int, 2> template_offset(const FrameSetup& frame, int t) {
  // Slice t is sample plane t*S. The nearest voxel of ray (u, v) rounds the
  // fixed-point position half up: (u*kOne - offset + kHalf) >> kFracBits,
  // which is u + ((kHalf - offset) >> kFracBits) because u*kOne is a whole
  // number of voxels. The shift is arithmetic (floor), so the offset is the
  // same for every ray: that is what makes it a template.
  const int plane = t * frame.supersampling;
  const auto d = [&](int axis) { return int((arith::kHalf - frame.offset(axis, plane)) >> arith::kFracBits); };
  return {d(0), d(1)};
}

std::vector<std::array<int, 3>> ray_template(const FrameSetup& frame, Connectivity c) {
  const int nk = frame.pdims[2];
  VPSIM_CHECK_GE(nk, 1);
  std::vector<std::array<int, 3>> out;
  out.reserve(size_t(nk) * (c == Connectivity::Six ? 3 : c == Connectivity::Eighteen ? 2 : 1));
  for (int t = 0; t < nk; ++t) {
    const auto [di, dj] = template_offset(frame, t);
    const std::array<int, 3> next{di, dj, t};
    if (!out.empty() && c != Connectivity::TwentySix) {
      // Insert voxels on the way from the previous slice's voxel with one
      // fixed rule for both modes: step i first, then j, then t. Stepping
      // within the slice before leaving it keeps t non-decreasing and makes
      // the 18-connected template a subsequence of the 6-connected one.
      // 18: only a step that changes all three coordinates needs a voxel, and
      //     (i stepped, j and t not) is it; the rest goes in one (j, t) step.
      // 6:  every changed in-plane coordinate gets its own step before t.
      std::array<int, 3> cur = out.back();
      const bool di_changes = cur[0] != next[0], dj_changes = cur[1] != next[1];
      if (c == Connectivity::Six) {
        if (di_changes) out.push_back(cur = {next[0], cur[1], cur[2]});
        if (dj_changes) out.push_back(cur = {next[0], next[1], cur[2]});
      } else if (di_changes && dj_changes) {
        out.push_back({next[0], cur[1], cur[2]});
      }
    }
    out.push_back(next);
  }
  return out;
}

}  // namespace vpsim
