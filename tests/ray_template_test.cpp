// Ray templates over random shears: connectivity, shared end points, and that
// translating the template in the base plane covers every voxel exactly once.
#include "golden/ray_template.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>

namespace vpsim {
namespace {

using arith::kHalf;
using arith::kOne;

// A frame with only the geometry the templates read, built by hand: offsets
// kept >= 0 over all planes as the driver does (offset_c absorbs a negative
// shear), plus a sub-voxel extra so rounding sees arbitrary fractions.
FrameSetup make_geometry(std::array<int, 3> dims, int s, std::array<int64_t, 2> d, std::array<int64_t, 2> extra) {
  FrameSetup f;
  f.pdims = dims;
  f.supersampling = s;
  f.planes = (dims[2] - 1) * s + 1;
  for (int a = 0; a < 2; ++a) {
    f.offset_d[a] = d[a];
    f.offset_c[a] = (d[a] < 0 ? -d[a] * int64_t(f.planes - 1) : 0) + extra[a];
  }
  return f;
}

std::vector<FrameSetup> random_frames() {
  std::mt19937_64 rng(20240611);
  auto odd = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng) | 1; };
  std::vector<FrameSetup> frames;
  // Special shears: none, the principal-axis limit, exact half-voxel ties.
  for (int64_t d : {int64_t(0), kOne, -kOne, kHalf, -kHalf, kOne / 3, -kOne / 3})
    for (int64_t e : {int64_t(0), kHalf, kOne - 1})
      frames.push_back(make_geometry({odd(1, 31), odd(1, 31), odd(1, 31)}, 1, {d, -d / 2}, {e, e}));
  for (int n = 0; n < 300; ++n) {
    const int s = 1 << std::uniform_int_distribution<int>(0, 3)(rng);
    std::uniform_int_distribution<int64_t> shear(-kOne / s, kOne / s), frac(0, kOne - 1);
    frames.push_back(make_geometry({odd(1, 41), odd(1, 41), odd(1, 41)}, s, {shear(rng), shear(rng)},
                                   {frac(rng), frac(rng)}));
  }
  return frames;
}

int changed_coordinates(const std::array<int, 3>& a, const std::array<int, 3>& b) {
  int n = 0;
  for (int c = 0; c < 3; ++c) {
    EXPECT_LE(std::abs(a[c] - b[c]), 1);
    n += a[c] != b[c];
  }
  return n;
}

TEST(TemplateOffset, IsRoundHalfUpOfThePosition) {
  std::mt19937 rng(7);
  for (const FrameSetup& f : random_frames()) {
    for (int t = 0; t < f.pdims[2]; ++t) {
      const auto off = template_offset(f, t);
      const int plane = t * f.supersampling;
      for (int u : {0, 1, 17, int(rng() % 1000)}) {
        for (int a = 0; a < 2; ++a) {
          const int64_t pos = int64_t(u) * kOne - f.offset(a, plane);
          EXPECT_EQ(u + off[a], (pos + kHalf) >> arith::kFracBits);
          // Nearest in real arithmetic, ties up.
          const double x = double(pos) / double(kOne);
          EXPECT_EQ(u + off[a], int(std::floor(x + 0.5)));
        }
      }
    }
  }
}

TEST(RayTemplate, StraightWithoutShear) {
  const FrameSetup f = make_geometry({5, 5, 9}, 1, {0, 0}, {0, 0});
  const auto t26 = ray_template(f, Connectivity::TwentySix);
  ASSERT_EQ(t26.size(), 9u);
  for (int t = 0; t < 9; ++t) EXPECT_EQ(t26[t], (std::array<int, 3>{0, 0, t}));
  EXPECT_EQ(ray_template(f, Connectivity::Six), t26);
  EXPECT_EQ(ray_template(f, Connectivity::Eighteen), t26);
}

TEST(RayTemplate, DiagonalShearSteps) {
  // Shear of -1 voxel per slice in both i and j: every 26-step is diagonal,
  // the 18 template adds one voxel per step and the 6 template two.
  const FrameSetup f = make_geometry({5, 5, 4}, 1, {kOne, kOne}, {0, 0});
  const auto t26 = ray_template(f, Connectivity::TwentySix);
  ASSERT_EQ(t26.size(), 4u);
  EXPECT_EQ(t26[3], (std::array<int, 3>{-3, -3, 3}));
  const auto t18 = ray_template(f, Connectivity::Eighteen);
  ASSERT_EQ(t18.size(), 7u);
  EXPECT_EQ(t18[1], (std::array<int, 3>{-1, 0, 0}));  // i first
  const auto t6 = ray_template(f, Connectivity::Six);
  ASSERT_EQ(t6.size(), 10u);
  EXPECT_EQ(t6[1], (std::array<int, 3>{-1, 0, 0}));
  EXPECT_EQ(t6[2], (std::array<int, 3>{-1, -1, 0}));
  EXPECT_EQ(t6[3], (std::array<int, 3>{-1, -1, 1}));
}

TEST(RayTemplate, TwentySixHasOneVoxelPerSliceAndIsConnected) {
  for (const FrameSetup& f : random_frames()) {
    const auto t26 = ray_template(f, Connectivity::TwentySix);
    ASSERT_EQ(int(t26.size()), f.pdims[2]);
    for (int t = 0; t < f.pdims[2]; ++t) {
      EXPECT_EQ(t26[t][2], t);
      const auto off = template_offset(f, t);
      EXPECT_EQ(t26[t][0], off[0]);
      EXPECT_EQ(t26[t][1], off[1]);
      if (t > 0) {
        EXPECT_GE(changed_coordinates(t26[t - 1], t26[t]), 1);
      }
    }
  }
}

TEST(RayTemplate, EighteenAndSixConnectivity) {
  for (const FrameSetup& f : random_frames()) {
    const auto t26 = ray_template(f, Connectivity::TwentySix);
    for (Connectivity c : {Connectivity::Eighteen, Connectivity::Six}) {
      const auto tc = ray_template(f, c);
      ASSERT_FALSE(tc.empty());
      EXPECT_EQ(tc.front(), t26.front());
      EXPECT_EQ(tc.back(), t26.back());
      for (size_t n = 1; n < tc.size(); ++n) {
        const int changed = changed_coordinates(tc[n - 1], tc[n]);
        if (c == Connectivity::Six) {
          EXPECT_EQ(changed, 1);
        } else {
          EXPECT_GE(changed, 1);
          EXPECT_LE(changed, 2);
        }
      }
      // The 26-connected voxels all remain, in order: only insertions.
      size_t m = 0;
      for (const auto& v : tc) m += m < t26.size() && v == t26[m];
      EXPECT_EQ(m, t26.size());
    }
  }
}

TEST(RayTemplate, TranslationCoversEverySliceExactlyOnce) {
  for (const FrameSetup& f : random_frames()) {
    const int last = (f.pdims[2] - 1) * f.supersampling;
    const auto t26 = ray_template(f, Connectivity::TwentySix);
    for (int a = 0; a < 2; ++a) {
      const int64_t max_off = std::max(f.offset(a, 0), f.offset(a, last));
      ASSERT_GE(std::min(f.offset(a, 0), f.offset(a, last)), 0);
      const int base = int((max_off + kHalf) >> arith::kFracBits) + f.pdims[a];
      for (int t = 0; t < f.pdims[2]; ++t) {
        std::vector<int> hits(size_t(f.pdims[a]), 0);
        for (int u = 0; u < base; ++u) {
          const int i = u + t26[t][a];
          if (i >= 0 && i < f.pdims[a]) ++hits[size_t(i)];
        }
        for (int i = 0; i < f.pdims[a]; ++i) ASSERT_EQ(hits[size_t(i)], 1) << "axis " << a << " t " << t << " i " << i;
      }
    }
  }
}

}  // namespace
}  // namespace vpsim
