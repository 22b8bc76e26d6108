// The driver's shear-warp geometry: principal axis, shear, base plane, warp.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "golden/input/errors.h"
#include "golden/frame/frame.h"
#include "golden/raycaster.h"

namespace vpsim {
namespace {

Volume make_volume(std::array<int, 3> dims, std::array<double, 3> spacing = {1, 1, 1}) {
  Volume v;
  v.dims = dims;
  v.spacing = spacing;
  v.bits = 8;
  v.voxels.assign(v.voxel_count(), 100);
  return v;
}

Scene scene_looking(const Vec3d& direction) {
  Scene s;
  s.view.direction = direction;
  s.view.up = std::abs(direction[1]) > 0.9 ? Vec3d{0, 0, 1} : Vec3d{0, 1, 0};
  s.classification.points = {{0, 1, 1, 1, 0}, {1, 1, 1, 1, 1}};
  s.shading.lights = {Light{}};
  return s;
}

TEST(Frame, PrincipalAxisAndFlipForAllSixDirections) {
  const Volume vol = make_volume({7, 9, 11});
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {1, -1}) {
      Vec3d d{0.2, -0.15, 0.1};
      d[axis] = sign;
      const FrameSetup f = make_frame(scene_looking(d), vol);
      EXPECT_EQ(f.perm[2], axis);
      EXPECT_EQ(f.flip_k, sign < 0);
      EXPECT_EQ(f.pdims[2], vol.dims[axis]);
    }
}

TEST(Frame, SpacingDecidesThePrincipalAxis) {
  // 45 degrees between x and z, but z voxels are twice as long: the ray
  // crosses more x voxels per mm, so x is principal.
  const Volume vol = make_volume({10, 10, 10}, {1, 1, 2});
  const FrameSetup f = make_frame(scene_looking({1, 0, 1.05}), vol);
  EXPECT_EQ(f.perm[2], 0);
}

TEST(Frame, EverySampleOfEveryPlaneLandsInTheBasePlane) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1, 1);
  const Volume vol = make_volume({13, 6, 9}, {1, 1.5, 0.75});
  for (int n = 0; n < 50; ++n) {
    Scene s = scene_looking({uni(rng), uni(rng), uni(rng)});
    s.sampling.supersampling = 1 << (n % 4);
    const FrameSetup f = make_frame(s, vol);
    EXPECT_EQ(f.planes, (f.pdims[2] - 1) * f.supersampling + 1);
    for (int a = 0; a < 2; ++a) EXPECT_LE(std::abs(f.offset_d[a]), arith::kOne / f.supersampling);
    for (int p = 0; p < f.planes; ++p)
      for (int a = 0; a < 2; ++a) {
        const int64_t o = f.offset(a, p);
        ASSERT_GE(o, 0);
        // The last voxel column of the slice maps inside the base plane.
        const int64_t last_u = (o + int64_t(f.pdims[a] - 1) * arith::kOne) >> arith::kFracBits;
        ASSERT_LT(last_u + 1, (a == 0 ? f.base_width : f.base_height) + 1);
      }
  }
}

TEST(Frame, SampleSpacingMatchesTheViewDirection) {
  const Volume vol = make_volume({16, 16, 16}, {1, 1, 2});
  for (int S : {1, 2, 4}) {
    Scene s = scene_looking({0, 0, -1});
    s.sampling.supersampling = S;
    EXPECT_NEAR(make_frame(s, vol).sample_spacing_mm, 2.0 / S, 1e-12);
  }
  // Along the diagonal of unit voxels one slice step is sqrt(3) mm.
  EXPECT_NEAR(make_frame(scene_looking({1, 1, 1}), make_volume({8, 8, 8})).sample_spacing_mm, std::sqrt(3.0),
              1e-4);
}

TEST(Frame, WarpAgreesWithTheProjectionOfEveryPlane) {
  // A ray's points on all planes project onto one image point: the base-plane
  // to image map is the projection along the view direction.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-1, 1);
  const Volume vol = make_volume({11, 8, 14}, {1.2, 1, 0.8});
  for (int n = 0; n < 30; ++n) {
    Scene s = scene_looking({uni(rng), uni(rng), uni(rng)});
    s.view.width = 200;
    s.view.height = 150;
    const FrameSetup f = make_frame(s, vol);
    const ViewBasis basis = view_basis(s.view);
    const int u = f.base_width / 2, v = f.base_height / 2;
    const auto expect = f.base_to_image.apply(u, v);
    for (int p = 0; p < f.planes; p += 3) {
      const auto obj = f.object_position(int64_t(u) * arith::kOne - f.offset(0, p),
                                         int64_t(v) * arith::kOne - f.offset(1, p), f.pos_k(p));
      const auto img = project_to_image(s.view, vol, basis, obj);
      // The fixed-point shear rounds the ray direction by <= 2^-17 voxel per plane.
      EXPECT_NEAR(img[0], expect[0], 1e-2);
      EXPECT_NEAR(img[1], expect[1], 1e-2);
    }
  }
}

TEST(Frame, ObjectPositionUndoesPermutationAndFlip) {
  const Volume vol = make_volume({5, 6, 7});
  const FrameSetup f = make_frame(scene_looking({0.1, -1, 0.2}), vol);  // principal y, flipped
  ASSERT_EQ(f.perm[2], 1);
  ASSERT_TRUE(f.flip_k);
  const auto p = f.object_position(2 * arith::kOne, 3 * arith::kOne, 0);
  EXPECT_EQ(p[f.perm[0]], 2);
  EXPECT_EQ(p[f.perm[1]], 3);
  EXPECT_EQ(p[1], 5);  // t = 0 is the far end of y
  // The permuted voxel index addresses the same voxel.
  EXPECT_EQ(f.voxel_index(2, 3, 0), int64_t(vol.index(int(p[0]), int(p[1]), int(p[2]))));
}

TEST(Frame, CropMaskFollowsThePermutation) {
  const Volume vol = make_volume({9, 9, 9});
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {1, -1}) {
      Vec3d d{0.1, 0.2, 0.15};
      d[axis] = sign;
      Scene s = scene_looking(d);
      s.crop.enabled = true;
      s.crop.mask = 1u << (2 + 3 * 0 + 9 * 1);  // above in x, below in y, inside in z
      s.crop.x = {2, 6};
      s.crop.y = {2, 6};
      s.crop.z = {2, 6};
      const FrameSetup f = make_frame(s, vol);
      // Find the permuted digits of object point (7, 1, 4) and check the bit.
      std::array<int64_t, 3> pos{};
      const std::array<double, 3> obj{7, 1, 4};
      for (int a = 0; a < 3; ++a) {
        const double c = obj[f.perm[a]];
        pos[a] = int64_t(((a == 2 && f.flip_k) ? (f.pdims[2] - 1 - c) : c) * double(arith::kOne));
      }
      const int di = arith::crop_digit(pos[0], f.crop_lo[0], f.crop_hi[0]);
      const int dj = arith::crop_digit(pos[1], f.crop_lo[1], f.crop_hi[1]);
      const int dk = arith::crop_digit(pos[2], f.crop_lo[2], f.crop_hi[2]);
      EXPECT_TRUE(arith::crop_keeps(f.crop_mask, di, dj, dk)) << axis << " " << sign;
      EXPECT_EQ(__builtin_popcount(f.crop_mask), 1);
    }
}

TEST(Frame, NearestRequiresNoSupersampling) {
  Scene s = scene_looking({0, 0, 1});
  s.sampling.interpolation = Interpolation::Nearest;
  s.sampling.supersampling = 2;
  EXPECT_THROW(make_frame(s, make_volume({4, 4, 4})), InputError);
}

}  // namespace
}  // namespace vpsim
