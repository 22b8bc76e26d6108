// Ray templates (Yagel 1991): the voxelised ray that, translated in the base
// plane, generates every ray of an orthographic view. A 3D Bresenham walk in
// the frame's fixed-point geometry.
#pragma once

#include <array>
#include <vector>

#include "golden/frame/frame.h"

namespace vpsim {

enum class Connectivity { Six = 6, Eighteen = 18, TwentySix = 26 };

// The template of base-plane ray (0, 0) in permuted voxel coordinates (i, j, t),
// t = 0 .. Nk-1. 26-connected: exactly one voxel per slice, the voxel nearest
// the ray (round half up of the fixed-point position), consecutive voxels
// 26-adjacent. 18- and 6-connected: extra voxels inserted so that consecutive
// voxels differ in at most two coordinates (18) or one (6).
// Ray (u, v) is the template translated by (u, v).
std::vector<std::array<int, 3>> ray_template(const FrameSetup& frame, Connectivity c);

// The 26-connected template offset of slice t: the nearest voxel of ray (u, v)
// in slice t is (u + di, v + dj). Used by the nearest-neighbour mode.
std::array<int, 2> template_offset(const FrameSetup& frame, int t);

}  // namespace vpsim
