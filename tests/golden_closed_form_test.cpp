// The golden raycaster on scenes whose answer is known in closed form:
// MIP of a uniform ball, accumulated opacity of a constant slab, the exact
// gradient of a linear ramp, the compositing orders, opacity correction
// across supersampling, crop and clip sample counts, LMIP / MIP / MinIP on a
// constructed ray, the warp, thread-count independence and zero gradients.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

#include "tests/test_util.h"

namespace vpsim {
namespace {

using arith::kOne;

using test::constant_tf;
using test::in_volume;
using test::normalized;
using test::sample_position;

// Views: exactly along each axis (both signs), then oblique ones.
std::vector<Vec3d> test_directions(int oblique, unsigned seed) {
  std::vector<Vec3d> d = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  for (int n = 0; n < oblique; ++n) d.push_back(normalized({g(rng), g(rng), g(rng)}));
  return d;
}

Scene scene_for(const Vec3d& direction, int size = 64) { return test::unshaded_view(direction, size, {0.2, 0.4, 0.6}); }


std::string dir_text(const Vec3d& d) {
  return "direction (" + std::to_string(d[0]) + ", " + std::to_string(d[1]) + ", " + std::to_string(d[2]) + ")";
}

// ---------------------------------------------------------------------------

// Signed distance of a point from a convex polygon (negative inside).
double polygon_distance(std::vector<std::array<double, 2>> pts, std::array<double, 2> q) {
  std::sort(pts.begin(), pts.end());
  auto cross = [](const std::array<double, 2>& o, const std::array<double, 2>& a, const std::array<double, 2>& b) {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  };
  std::vector<std::array<double, 2>> hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {  // Andrew's monotone chain, counter-clockwise
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  double d = -1e300;
  for (size_t i = 0; i < hull.size(); ++i) {
    const auto &a = hull[i], &b = hull[(i + 1) % hull.size()];
    const double ex = b[0] - a[0], ey = b[1] - a[1];
    d = std::max(d, -(ex * (q[1] - a[1]) - ey * (q[0] - a[0])) / std::hypot(ex, ey));
  }
  return d;
}

TEST(GoldenClosedForm, MipOfUniformBall) {
  // Ball of voxel value 204 (= 0.8 of 255), radius 0.6 of the half-size: 9.6 mm.
  const Volume vol = load_volume("builtin:sphere?n=33&bits=8&value=0.8&r=0.6");
  const double radius_mm = 0.6 * 16;
  int checked_in = 0, checked_zero = 0, checked_bg = 0;
  for (const Vec3d& d : test_directions(5, 3)) {
    for (int S : {1, 2}) {
      SCOPED_TRACE(dir_text(d) + " S=" + std::to_string(S));
      Scene s = scene_for(d, 72);
      s.compositing.mode = CompositeMode::Mip;
      s.sampling.supersampling = S;
      const test::Rendered r = test::render(s, vol);
      const ViewBasis basis = view_basis(s.view);
      const std::array<double, 3> c{16, 16, 16};
      const auto pc = project_to_image(s.view, vol, basis, c);
      const auto pr = project_to_image(s.view, vol, basis, {c[0] + basis.right[0], c[1] + basis.right[1],
                                                            c[2] + basis.right[2]});
      const double px_per_mm = std::hypot(pr[0] - pc[0], pr[1] - pc[1]);
      std::vector<std::array<double, 2>> corners;
      for (int m = 0; m < 8; ++m)
        corners.push_back(project_to_image(s.view, vol, basis, {m & 1 ? 32.0 : 0.0, m & 2 ? 32.0 : 0.0, m & 4 ? 32.0 : 0.0}));
      for (int y = 0; y < s.view.height; ++y) {
        for (int x = 0; x < s.view.width; ++x) {
          const double rho = std::hypot(x - pc[0], y - pc[1]) / px_per_mm;  // mm from the ball's axis
          const double edge = polygon_distance(corners, {double(x), double(y)});
          const arith::Rgba& p = r.final_image.at(x, y);
          // Margins: the trilinear support (sqrt 3 voxels) plus the warp's
          // (one base-plane texel, up to sqrt 2 voxels across the image).
          if (rho < radius_mm - 3.5) {
            ASSERT_NEAR(p.r, 0.8, 1e-6) << x << "," << y;
            ASSERT_NEAR(p.g, 0.8, 1e-6) << x << "," << y;
            ASSERT_NEAR(p.b, 0.8, 1e-6) << x << "," << y;
            ++checked_in;
          } else if (rho > radius_mm + 3.5 && edge < -3) {
            ASSERT_NEAR(p.r, 0, 1e-6) << x << "," << y;  // inside the box, outside the ball: MIP 0, opaque
            ASSERT_NEAR(p.b, 0, 1e-6) << x << "," << y;
            ++checked_zero;
          } else if (edge > 3) {
            ASSERT_NEAR(p.r, 0.2, 1e-6) << x << "," << y;  // no sample: the background
            ASSERT_NEAR(p.g, 0.4, 1e-6) << x << "," << y;
            ASSERT_NEAR(p.b, 0.6, 1e-6) << x << "," << y;
            ++checked_bg;
          }
        }
      }
    }
  }
  EXPECT_GT(checked_in, 2000);
  EXPECT_GT(checked_zero, 2000);
  EXPECT_GT(checked_bg, 2000);
}

// ---------------------------------------------------------------------------

struct SlabCase {
  std::string spec;
  double reference_spacing;
};

TEST(GoldenClosedForm, ConstantSlabAccumulatedOpacity) {
  const double a = 0.15, col[3] = {0.9, 0.5, 0.25};
  for (const SlabCase& c : {SlabCase{"builtin:constant?dims=12x10x14&bits=8", 0},
                            SlabCase{"builtin:constant?dims=11x13x9&bits=12&spacing=1,1.5,0.75", 0},
                            SlabCase{"builtin:constant?n=10&bits=8&spacing=1.25,1,2", 1.7}}) {
    const Volume vol = load_volume(c.spec);
    for (const Vec3d& d : test_directions(6, 17)) {
      for (int S : {1, 2, 4}) {
        SCOPED_TRACE(c.spec + " " + dir_text(d) + " S=" + std::to_string(S));
        Scene s = scene_for(d);
        s.classification.points = constant_tf(col[0], col[1], col[2], a);
        s.classification.reference_spacing = c.reference_spacing;
        s.sampling.supersampling = S;
        const test::Rendered r = test::render(s, vol);
        const FrameSetup& f = r.frame;
        const SampleProber probe(f, vol);
        const double d0 = c.reference_spacing > 0 ? c.reference_spacing
                                                  : std::min({vol.spacing[0], vol.spacing[1], vol.spacing[2]});
        const double ac = 1 - std::pow(1 - a, f.sample_spacing_mm / d0);
        uint64_t total = 0;
        int opaque_rays = 0;
        for (int v = 0; v < f.base_height; ++v) {
          for (int u = 0; u < f.base_width; ++u) {
            int n = 0;
            for (int p = 0; p < f.planes; ++p) {
              const bool inside = probe(u, v, p).inside;
              ASSERT_EQ(inside, in_volume(vol, sample_position(f, u, v, p))) << "sample " << u << "," << v << "," << p;
              n += inside;
            }
            total += n;
            opaque_rays += n > 0;
            const double A = 1 - std::pow(1 - ac, n);
            const arith::Rgba& px = r.golden.base_plane.at(u, v);
            ASSERT_NEAR(px.a, A, 1e-5) << "ray " << u << "," << v << " n=" << n;
            ASSERT_NEAR(px.r, col[0] * A, 1e-5) << "ray " << u << "," << v;
            ASSERT_NEAR(px.g, col[1] * A, 1e-5) << "ray " << u << "," << v;
            ASSERT_NEAR(px.b, col[2] * A, 1e-5) << "ray " << u << "," << v;
          }
        }
        EXPECT_EQ(r.golden.stats.samples, total);
        EXPECT_EQ(r.golden.stats.composited, total);
        EXPECT_EQ(r.golden.stats.rays, uint64_t(opaque_rays));
      }
    }
  }
}

// The sample count itself: viewed exactly along an axis, base-plane rays run
// along voxel columns (no shear, no fractional offset), so each of the Ni x Nj
// columns is one ray meeting every plane, and no other ray has a sample.
TEST(GoldenClosedForm, AxisRaysMeetEveryPlane) {
  const Volume vol = load_volume("builtin:constant?dims=12x10x14&bits=8");
  for (int axis = 0; axis < 3; ++axis) {
    for (int S : {1, 2, -1, -2}) {  // sign: the view direction
      Vec3d d{0, 0, 0};
      d[axis] = S > 0 ? 1 : -1;
      S = std::abs(S);
      Scene s = scene_for(d);
      s.sampling.supersampling = S;
      const FrameSetup f = make_frame(s, vol);
      const SampleProber probe(f, vol);
      ASSERT_EQ(f.perm[2], axis);
      ASSERT_EQ(f.flip_k, d[axis] < 0);
      ASSERT_EQ(f.planes, (vol.dims[axis] - 1) * S + 1);
      ASSERT_NEAR(f.sample_spacing_mm, vol.spacing[axis] / S, 1e-12);
      int full = 0;
      for (int v = 0; v < f.base_height; ++v)
        for (int u = 0; u < f.base_width; ++u) {
          int n = 0;
          for (int p = 0; p < f.planes; ++p) n += probe(u, v, p).inside;
          ASSERT_TRUE(n == 0 || n == f.planes) << u << "," << v;
          full += n == f.planes;
        }
      EXPECT_EQ(full, vol.dims[(axis + 1) % 3] * vol.dims[(axis + 2) % 3]);
    }
  }
}

// ---------------------------------------------------------------------------

TEST(GoldenClosedForm, LinearRampGradientIsExact) {
  const int g[3] = {2, -3, 1};
  for (const std::array<double, 3> spacing : {std::array<double, 3>{1, 1, 1}, std::array<double, 3>{0.8, 1.25, 2}}) {
    const std::string spec = "builtin:ramp?n=16&bits=8&c0=100&gx=2&gy=-3&gz=1&spacing=" + std::to_string(spacing[0]) +
                             "," + std::to_string(spacing[1]) + "," + std::to_string(spacing[2]);
    const Volume vol = load_volume(spec);
    const Vec3d exact{g[0] / spacing[0], g[1] / spacing[1], g[2] / spacing[2]};
    const double exact_len = std::sqrt(exact[0] * exact[0] + exact[1] * exact[1] + exact[2] * exact[2]);
    for (const Vec3d& d : test_directions(8, 5)) {
      for (GradientEstimator est : {GradientEstimator::SampleGrid, GradientEstimator::VoxelInterpolated}) {
        for (int S : {1, 2}) {
          SCOPED_TRACE(spec + " " + dir_text(d) + " S=" + std::to_string(S) + " " + to_string(est));
          Scene s = scene_for(d);
          s.shading.enabled = true;
          s.sampling.gradient = est;
          s.sampling.supersampling = S;
          const FrameSetup f = make_frame(s, vol);
          const SampleProber probe(f, vol);
          int interior = 0;
          for (int v = 0; v < f.base_height; ++v)
            for (int u = 0; u < f.base_width; ++u)
              for (int p = 0; p < f.planes; ++p) {
                const auto x = sample_position(f, u, v, p);
                bool deep = true;
                for (int a = 0; a < 3; ++a) deep = deep && x[a] >= 2 && x[a] <= vol.dims[a] - 3;
                if (!deep) continue;
                const SampleProbe pr = probe(u, v, p);
                ASSERT_TRUE(pr.inside);
                ASSERT_NEAR(pr.value, 100 + g[0] * x[0] + g[1] * x[1] + g[2] * x[2], 1e-3) << u << "," << v << "," << p;
                double err = 0;
                for (int a = 0; a < 3; ++a) err += (pr.gradient_object[a] - exact[a]) * (pr.gradient_object[a] - exact[a]);
                ASSERT_LE(std::sqrt(err) / exact_len, 1e-5)
                    << "sample " << u << "," << v << "," << p << " at (" << x[0] << ", " << x[1] << ", " << x[2]
                    << "): gradient (" << pr.gradient_object[0] << ", " << pr.gradient_object[1] << ", "
                    << pr.gradient_object[2] << "), exact (" << exact[0] << ", " << exact[1] << ", " << exact[2] << ")";
                ++interior;
              }
          EXPECT_GT(interior, 500);
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------

// Phong in closed form: a ramp along z alone has the normal n = (0, 0, -1)
// at every sample (faces included: edge extension halves the z difference
// but keeps its direction), so with a constant TF every ray's colour is
// A (c (ka + kd D) + ks S), D and S summed over the lights with n·L > 0, the
// lights taken from view space through the view basis (right, up, -forward).
TEST(GoldenClosedForm, PhongOnAPlanarGradient) {
  const Volume vol = load_volume("builtin:ramp?dims=10x11x12&bits=8&c0=20&gx=0&gy=0&gz=5&spacing=1.2,0.9,1.5");
  const double col[3] = {0.9, 0.6, 0.3}, a = 0.12;
  int gated = 0, lit = 0;
  for (const Vec3d& d : test_directions(10, 71)) {
    for (GradientEstimator est : {GradientEstimator::SampleGrid, GradientEstimator::VoxelInterpolated}) {
      SCOPED_TRACE(dir_text(d) + " " + to_string(est));
      Scene s = scene_for(d);
      s.classification.points = constant_tf(col[0], col[1], col[2], a);
      s.shading.enabled = true;
      s.shading.ambient = 0.2;
      s.shading.diffuse = 0.6;
      s.shading.specular = 0.4;
      s.shading.exponent = 10;
      Light head, other;
      head.color = {0.5, 0.5, 0.5};
      other.direction = normalized({-0.3, 0.8, 0.5});
      other.color = {0.6, 0.3, 0.9};
      s.shading.lights = {head, other};
      s.sampling.gradient = est;
      const test::Rendered r = test::render(s, vol);
      // Expected colour per unit of accumulated opacity.
      const ViewBasis b = view_basis(s.view);
      const Vec3d n{0, 0, -1}, V = normalized({-b.forward[0], -b.forward[1], -b.forward[2]});
      auto dot = [](const Vec3d& x, const Vec3d& y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
      const double nv = dot(n, V);
      const Vec3d R{2 * nv * n[0] - V[0], 2 * nv * n[1] - V[1], 2 * nv * n[2] - V[2]};
      double D[3] = {0, 0, 0}, S[3] = {0, 0, 0};
      for (const Light& l : s.shading.lights) {
        Vec3d L;
        for (int k = 0; k < 3; ++k) L[k] = l.direction[0] * b.right[k] + l.direction[1] * b.up[k] + l.direction[2] * V[k];
        L = normalized(L);
        const double nl = dot(n, L), rl = dot(R, L);
        if (!(nl > 0)) {
          gated += rl > 0;  // ungated Phong would add a highlight here
          continue;
        }
        ++lit;
        const double spec = rl > 0 ? std::pow(rl, 10) : 0;
        for (int k = 0; k < 3; ++k) {
          D[k] += nl * l.color[k];
          S[k] += spec * l.color[k];
        }
      }
      int rays = 0;
      for (const arith::Rgba& p : r.golden.base_plane.pixels) {
        if (p.a == 0) continue;
        ++rays;
        const float c[3] = {p.r, p.g, p.b};
        for (int k = 0; k < 3; ++k)
          ASSERT_NEAR(c[k], p.a * (col[k] * (0.2 + 0.6 * D[k]) + 0.4 * S[k]), 2e-5) << "channel " << k;
      }
      EXPECT_GT(rays, 50);
    }
  }
  EXPECT_GT(gated, 0);  // the views include lights behind the surface ...
  EXPECT_GT(lit, 0);    // ... and in front of it
}

// ---------------------------------------------------------------------------

// Marschner–Lobb, shaded by a headlight and a side light (intensities
// summing to 1), with a soft TF (its ripple is near the Nyquist limit).
Scene shaded_ml_scene(const Vec3d& d) {
  Scene s = scene_for(d, 80);
  s.classification.points = test::ramp_tf(0.05, 1.0, 0.15);
  s.shading.enabled = true;
  Light head, side;
  head.color = {0.55, 0.55, 0.55};
  side.direction = normalized({0.5, 0.6, 0.6});
  side.color = {0.45, 0.3, 0.15};
  s.shading.lights = {head, side};
  return s;
}

TEST(GoldenClosedForm, FrontToBackEqualsBackToFront) {
  const Volume vol = load_volume("builtin:marschner-lobb?n=41&bits=12");
  for (const Vec3d& d : test_directions(3, 23)) {
    for (int S : {1, 2}) {
      SCOPED_TRACE(dir_text(d) + " S=" + std::to_string(S));
      Scene s = shaded_ml_scene(d);
      s.sampling.supersampling = S;
      const auto ftb = render_golden(make_frame(s, vol), vol, 1);
      s.compositing.mode = CompositeMode::BackToFront;
      const auto btf = render_golden(make_frame(s, vol), vol, 1);
      ASSERT_EQ(ftb.base_plane.pixels.size(), btf.base_plane.pixels.size());
      double max_alpha = 0;
      for (size_t i = 0; i < ftb.base_plane.pixels.size(); ++i) {
        const arith::Rgba &a = ftb.base_plane.pixels[i], &b = btf.base_plane.pixels[i];
        ASSERT_NEAR(a.r, b.r, 1e-5) << i;
        ASSERT_NEAR(a.g, b.g, 1e-5) << i;
        ASSERT_NEAR(a.b, b.b, 1e-5) << i;
        ASSERT_NEAR(a.a, b.a, 1e-5) << i;
        max_alpha = std::max<double>(max_alpha, a.a);
      }
      EXPECT_GT(max_alpha, 0.5);  // not a vacuous comparison
    }
  }
}

TEST(GoldenClosedForm, OpacityCorrectionMakesSupersamplingConsistent) {
  const Volume vol = load_volume("builtin:marschner-lobb?n=41&bits=12");
  for (const Vec3d& d : test_directions(2, 29)) {
    if (std::abs(d[0]) == 1 || std::abs(d[2]) == 1) continue;  // keep it short: -y, +y and the oblique ones
    SCOPED_TRACE(dir_text(d));
    std::vector<std::vector<test::Rgb>> images, uncorrected;
    for (int S : {1, 2, 4}) {
      Scene s = shaded_ml_scene(d);
      s.sampling.supersampling = S;
      images.push_back(test::rgb_of(test::render(s, vol).final_image));
      s.classification.opacity_correction = false;
      uncorrected.push_back(test::rgb_of(test::render(s, vol).final_image));
    }
    EXPECT_GE(test::psnr(images[0], images[1]), 35);
    EXPECT_GE(test::psnr(images[0], images[2]), 35);
    EXPECT_GE(test::psnr(images[1], images[2]), 35);
    std::printf("  S=1/2 %.2f dB, S=1/4 %.2f dB, S=2/4 %.2f dB; uncorrected S=1/4 %.2f dB\n",
                test::psnr(images[0], images[1]), test::psnr(images[0], images[2]), test::psnr(images[1], images[2]),
                test::psnr(uncorrected[0], uncorrected[2]));
    // Without the correction, S = 4 accumulates about four times the opacity.
    EXPECT_LT(test::psnr(uncorrected[0], uncorrected[2]), 30);
  }
}

// ---------------------------------------------------------------------------
// Crop and clip: a volume of ones with an opaque TF; the golden's count of
// composited samples against a count from the sample positions.

// VTK's preset masks (vtkVolumeMapper.h), written out independently.
constexpr unsigned kSubVolume = 0x0002000, kFence = 0x2ebfeba, kInvertedFence = 0x5140145, kCross = 0x0417410,
                   kInvertedCross = 0x7be8bef;

TEST(GoldenClosedForm, CropPresetMasksAreVtks) {
  EXPECT_EQ(crop_preset_mask(CropPreset::SubVolume), kSubVolume);
  EXPECT_EQ(crop_preset_mask(CropPreset::Fence), kFence);
  EXPECT_EQ(crop_preset_mask(CropPreset::InvertedFence), kInvertedFence);
  EXPECT_EQ(crop_preset_mask(CropPreset::Cross), kCross);
  EXPECT_EQ(crop_preset_mask(CropPreset::InvertedCross), kInvertedCross);
}

struct Count {
  uint64_t inside = 0, kept = 0, ambiguous = 0;
  std::vector<int> kept_per_ray;
};

// Walks every sample of the frame; keep(x) returns 1 kept, 0 removed, -1 too
// close to a boundary to call (clip planes with inexact coefficients).
template <typename Keep>
Count count_samples(const FrameSetup& f, const Volume& vol, Keep keep) {
  Count c;
  c.kept_per_ray.assign(size_t(f.base_width) * size_t(f.base_height), 0);
  for (int v = 0; v < f.base_height; ++v)
    for (int u = 0; u < f.base_width; ++u)
      for (int p = 0; p < f.planes; ++p) {
        const auto x = sample_position(f, u, v, p);
        if (!in_volume(vol, x)) continue;
        ++c.inside;
        const int k = keep(x);
        if (k < 0) {
          ++c.ambiguous;
        } else if (k) {
          ++c.kept;
          ++c.kept_per_ray[size_t(v) * size_t(f.base_width) + size_t(u)];
        }
      }
  return c;
}

void expect_counts(const test::Rendered& r, const Count& c) {
  EXPECT_EQ(r.golden.stats.samples, c.inside);
  EXPECT_GE(r.golden.stats.composited, c.kept);
  EXPECT_LE(r.golden.stats.composited, c.kept + c.ambiguous);
  EXPECT_GT(c.kept, 0u);
  EXPECT_LT(c.kept, c.inside);  // something was removed
  if (c.ambiguous) return;
  // With an opaque TF a ray is opaque exactly when it kept a sample.
  for (int v = 0; v < r.frame.base_height; ++v)
    for (int u = 0; u < r.frame.base_width; ++u) {
      const bool kept = c.kept_per_ray[size_t(v) * size_t(r.frame.base_width) + size_t(u)] > 0;
      ASSERT_EQ(r.golden.base_plane.at(u, v).a, kept ? 1.0f : 0.0f) << "ray " << u << "," << v;
    }
}

TEST(GoldenClosedForm, CropRemovesExactlyTheMaskedRegions) {
  const Volume vol = load_volume("builtin:constant?dims=14x12x16&bits=8&value=1");
  const std::array<double, 2> bx{4, 9}, by{3.5, 8}, bz{5, 11.25};
  auto digit = [](double x, const std::array<double, 2>& b) { return x < b[0] ? 0 : (x <= b[1] ? 1 : 2); };
  struct MaskCase {
    CropPreset preset;
    unsigned mask;
  };
  std::vector<MaskCase> cases = {{CropPreset::SubVolume, kSubVolume}, {CropPreset::Fence, kFence},
                                 {CropPreset::InvertedFence, kInvertedFence}, {CropPreset::Cross, kCross},
                                 {CropPreset::InvertedCross, kInvertedCross}};
  for (unsigned m : {0x5a3c96bu, 1u << 5, 0x7ffffffu ^ (1u << 22)}) cases.push_back({CropPreset::None, m});
  for (const Vec3d& d : test_directions(3, 41)) {
    for (const MaskCase& mc : cases) {
      for (int S : {1, 2}) {
        SCOPED_TRACE(dir_text(d) + " mask " + std::to_string(mc.mask) + " S=" + std::to_string(S));
        Scene s = scene_for(d);
        s.classification.points = constant_tf(1, 1, 1, 1);
        s.sampling.supersampling = S;
        s.crop.enabled = true;
        s.crop.preset = mc.preset;
        s.crop.mask = mc.preset == CropPreset::None ? mc.mask : 0x7ffffff;
        s.crop.x = bx;
        s.crop.y = by;
        s.crop.z = bz;
        const test::Rendered r = test::render(s, vol);
        const Count c = count_samples(r.frame, vol, [&](const std::array<double, 3>& x) {
          const int bit = digit(x[0], bx) + 3 * digit(x[1], by) + 9 * digit(x[2], bz);
          return int((mc.mask >> bit) & 1u);
        });
        expect_counts(r, c);
      }
    }
  }
}

// Kept by one plane: slab [d, d + thickness] or half-space n.p >= d, both
// inclusive; outside keeps the complement and the boundary. -1: within 1e-3 mm
// of a boundary, where the fixed-point plane coefficients (2^-16 mm per voxel)
// may decide either way; only planes whose coefficients n_a * spacing_a are
// exact in that format get an exact verdict there.
int clip_keeps(const ClipPlane& c, const Volume& vol, const std::array<double, 3>& x) {
  double d = 0;
  const Vec3d n = normalized(c.normal);
  bool exact_plane = true;
  for (int a = 0; a < 3; ++a) {
    d += n[a] * (x[a] - (vol.dims[a] - 1) / 2.0) * vol.spacing[a];
    const double coeff = n[a] * vol.spacing[a] * 65536;
    exact_plane = exact_plane && coeff == std::round(coeff);
  }
  const double lo = c.distance, hi = c.thickness ? lo + *c.thickness : 0;
  auto near = [&](double b) { return !exact_plane && std::abs(d - b) < 1e-3; };
  if (near(lo) || (c.thickness && near(hi))) return -1;
  const bool in = c.thickness ? (d >= lo && d <= hi) : d >= lo;
  if (c.keep == ClipKeep::Inside) return in;
  // Outside keeps the complement; the boundary itself is kept by both.
  const bool on_boundary = d == lo || (c.thickness && d == hi);
  return !in || on_boundary;
}

TEST(GoldenClosedForm, ClipPlanesRemoveExactlyTheClippedSamples) {
  const Volume vol = load_volume("builtin:constant?dims=14x12x16&bits=8&value=1&spacing=1,1.25,0.8");
  auto plane = [](Vec3d n, double dist, std::optional<double> thick, ClipKeep keep) {
    ClipPlane c;
    c.normal = normalized(n);
    c.distance = dist;
    c.thickness = thick;
    c.keep = keep;
    return c;
  };
  const std::vector<std::vector<ClipPlane>> cases = {
      {plane({0.3, -0.5, 0.8}, -1.7, 4.5, ClipKeep::Inside)},
      {plane({0.3, -0.5, 0.8}, -1.7, 4.5, ClipKeep::Outside)},
      {plane({-0.6, 0.2, 0.4}, 0.9, std::nullopt, ClipKeep::Inside)},
      {plane({-0.6, 0.2, 0.4}, 0.9, std::nullopt, ClipKeep::Outside)},
      {plane({1, 0, 0}, -2.5, 4.0, ClipKeep::Inside)},  // exact: boundaries x = 4, 8 on sample positions
      {plane({1, 0, 0}, 0.5, std::nullopt, ClipKeep::Inside)},  // exact: x >= 7
      {plane({0.2, 0.9, -0.1}, -3, std::nullopt, ClipKeep::Inside), plane({1, 1, 1}, -2, 5, ClipKeep::Outside)},
  };
  for (const Vec3d& d : test_directions(3, 43)) {
    for (size_t i = 0; i < cases.size(); ++i) {
      for (int S : {1, 2}) {
        SCOPED_TRACE(dir_text(d) + " clip case " + std::to_string(i) + " S=" + std::to_string(S));
        Scene s = scene_for(d);
        s.classification.points = constant_tf(1, 1, 1, 1);
        s.sampling.supersampling = S;
        s.clip = cases[i];
        const test::Rendered r = test::render(s, vol);
        const Count c = count_samples(r.frame, vol, [&](const std::array<double, 3>& x) {
          int keep = 1;
          for (const ClipPlane& cp : cases[i]) {
            const int k = clip_keeps(cp, vol, x);
            if (k == 0) return 0;
            if (k < 0) keep = -1;
          }
          return keep;
        });
        expect_counts(r, c);
        EXPECT_LT(double(c.ambiguous), 0.01 * double(c.inside));
      }
    }
  }
}

// Falloff: each sample's opacity (and so its associated colour) is scaled by
// the product over planes of 1 - beyond / falloff, clamped to [0, 1]
// (test::clip_weight); with a constant TF a ray's opacity is then
// 1 - prod(1 - w_i a').
using test::clip_weight;

TEST(GoldenClosedForm, ClipFalloffWeightsOpacity) {
  const Volume vol = load_volume("builtin:constant?dims=14x12x16&bits=8&spacing=1,1.25,0.8");
  const auto plane = test::clip_plane;
  const std::vector<std::vector<ClipPlane>> cases = {
      {plane({0.3, -0.5, 0.8}, -1.7, 4.5, ClipKeep::Inside, 3)},
      {plane({0.3, -0.5, 0.8}, -1.7, 6.5, ClipKeep::Outside, 2)},
      {plane({-0.6, 0.2, 0.4}, 0.9, std::nullopt, ClipKeep::Inside, 4)},
      {plane({-0.6, 0.2, 0.4}, 0.9, std::nullopt, ClipKeep::Outside, 1.5),
       plane({0.1, 0.9, 0.3}, -2, std::nullopt, ClipKeep::Inside, 2.5)},
  };
  const double a = 0.3, col[3] = {0.7, 0.8, 0.9};
  for (const Vec3d& d : test_directions(3, 47)) {
    for (size_t i = 0; i < cases.size(); ++i) {
      SCOPED_TRACE(dir_text(d) + " clip case " + std::to_string(i));
      Scene s = scene_for(d);
      s.classification.points = constant_tf(col[0], col[1], col[2], a);
      s.clip = cases[i];
      const test::Rendered r = test::render(s, vol);
      const FrameSetup& f = r.frame;
      const double ac = 1 - std::pow(1 - a, f.sample_spacing_mm / 0.8);
      int partial = 0;
      for (int v = 0; v < f.base_height; ++v)
        for (int u = 0; u < f.base_width; ++u) {
          double t = 1;
          for (int p = 0; p < f.planes; ++p) {
            const auto x = sample_position(f, u, v, p);
            if (!in_volume(vol, x)) continue;
            const double w = clip_weight(cases[i], vol, x);
            partial += w > 0 && w < 1;
            t *= 1 - w * ac;
          }
          const arith::Rgba& px = r.golden.base_plane.at(u, v);
          ASSERT_NEAR(px.a, 1 - t, 1e-4) << "ray " << u << "," << v;
          ASSERT_NEAR(px.g, col[1] * (1 - t), 1e-4) << "ray " << u << "," << v;
        }
      EXPECT_GT(partial, 100);  // the ramps were sampled
    }
  }
}

// ---------------------------------------------------------------------------

TEST(GoldenClosedForm, LmipMipMinIpOnAConstructedRay) {
  // 3 x 3 x 8, identical columns; the profile along z.
  const int profile[8] = {10, 50, 200, 120, 250, 30, 180, 20};
  const Volume vol = test::make_volume({3, 3, 8}, {1, 1, 1}, 8, [&](int, int, int z) { return profile[z]; });
  struct Expect {
    CompositeMode mode;
    double threshold;
    Vec3d direction;
    int value;
  };
  // Viewed along +z the ray meets z = 0 first; along -z, z = 7 first.
  const Expect cases[] = {
      {CompositeMode::Lmip, 0.5, {0, 0, 1}, 200},   // first local max >= 127.5 (not 250)
      {CompositeMode::Lmip, 0.5, {0, 0, -1}, 180},  // from the other side
      {CompositeMode::Lmip, 0.85, {0, 0, 1}, 250},  // only 250 reaches 216.75
      {CompositeMode::Lmip, 0.99, {0, 0, 1}, 250},  // nothing reaches it: the MIP
      {CompositeMode::Lmip, 0.1, {0, 0, 1}, 200},   // 10 < 25.5; 50 reaches it and rises to 200
      {CompositeMode::Mip, 0.5, {0, 0, 1}, 250},
      {CompositeMode::Mip, 0.5, {0, 0, -1}, 250},
      {CompositeMode::MinIp, 0.5, {0, 0, 1}, 10},
      {CompositeMode::MinIp, 0.5, {0, 0, -1}, 10},
  };
  for (const Expect& e : cases) {
    for (int S : {1, 2, 4}) {
      SCOPED_TRACE(std::string(to_string(e.mode)) + " threshold " + std::to_string(e.threshold) + " " +
                   dir_text(e.direction) + " S=" + std::to_string(S));
      Scene s = scene_for(e.direction, 16);
      s.compositing.mode = e.mode;
      s.compositing.lmip_threshold = e.threshold;
      s.sampling.supersampling = S;
      const FrameSetup f = make_frame(s, vol);
      const GoldenResult g = render_golden(f, vol, 1);
      int found = 0;
      for (int v = 0; v < f.base_height; ++v)
        for (int u = 0; u < f.base_width; ++u) {
          const auto x = sample_position(f, u, v, 0);
          if (std::abs(x[0] - 1) > 1e-9 || std::abs(x[1] - 1) > 1e-9) continue;
          ++found;
          const arith::Rgba& p = g.base_plane.at(u, v);
          EXPECT_NEAR(p.r, e.value / 255.0, 1e-6);
          EXPECT_EQ(p.r, p.g);
          EXPECT_EQ(p.r, p.b);
          EXPECT_EQ(p.a, 1.0f);
        }
      EXPECT_EQ(found, 1) << "the centre ray of the column";
    }
  }
}

// ---------------------------------------------------------------------------

// The warp, recomputed: each final pixel centre (x, y) maps to the base plane
// by the inverse of base_to_image; bilinear there, texels outside the base
// plane transparent; then over the background.
TEST(GoldenClosedForm, WarpSamplesTheBasePlaneAtPixelCentres) {
  const Volume vol = load_volume("builtin:marschner-lobb?n=24&bits=12");
  for (const Vec3d& d : test_directions(3, 67)) {
    SCOPED_TRACE(dir_text(d));
    Scene s = shaded_ml_scene(d);
    s.view.width = 50;
    s.view.height = 37;
    s.view.zoom = 1.4;
    const test::Rendered r = test::render(s, vol);
    const Image& base = r.golden.base_plane;
    const auto& m = r.frame.base_to_image.m;
    const double det = m[0] * m[4] - m[1] * m[3];
    ASSERT_NE(det, 0);
    ASSERT_EQ(r.final_image.width, 50);
    ASSERT_EQ(r.final_image.height, 37);
    auto texel = [&](int u, int v) {
      return (u < 0 || v < 0 || u >= base.width || v >= base.height) ? arith::Rgba{} : base.at(u, v);
    };
    for (int y = 0; y < 37; ++y)
      for (int x = 0; x < 50; ++x) {
        const double dx = x - m[2], dy = y - m[5];
        const double bu = (m[4] * dx - m[1] * dy) / det, bv = (-m[3] * dx + m[0] * dy) / det;
        const int u0 = int(std::floor(bu)), v0 = int(std::floor(bv));
        const double fu = bu - u0, fv = bv - v0;
        double c[4] = {0, 0, 0, 0};
        for (int k = 0; k < 4; ++k) {
          const int du = k & 1, dv = k >> 1;
          const double w = (du ? fu : 1 - fu) * (dv ? fv : 1 - fv);
          const arith::Rgba t = texel(u0 + du, v0 + dv);
          c[0] += w * t.r;
          c[1] += w * t.g;
          c[2] += w * t.b;
          c[3] += w * t.a;
        }
        const arith::Rgba& p = r.final_image.at(x, y);
        ASSERT_NEAR(p.r, c[0] + (1 - c[3]) * 0.2, 1e-5) << x << "," << y;
        ASSERT_NEAR(p.g, c[1] + (1 - c[3]) * 0.4, 1e-5) << x << "," << y;
        ASSERT_NEAR(p.b, c[2] + (1 - c[3]) * 0.6, 1e-5) << x << "," << y;
      }
  }
}

// ---------------------------------------------------------------------------

TEST(GoldenClosedForm, ThreadCountDoesNotChangeABit) {
  const Volume vol = load_volume("builtin:marschner-lobb?n=41&bits=12");
  for (CompositeMode mode : {CompositeMode::FrontToBack, CompositeMode::BackToFront, CompositeMode::Mip}) {
    for (const Vec3d& d : test_directions(2, 53)) {
      if (std::abs(d[0]) == 1 || std::abs(d[1]) == 1) continue;
      SCOPED_TRACE(dir_text(d) + " " + to_string(mode));
      Scene s = shaded_ml_scene(d);
      s.compositing.mode = mode;
      s.sampling.supersampling = 2;
      const FrameSetup f = make_frame(s, vol);
      ASSERT_GT(f.base_height, 32);  // several bands of rows
      const GoldenResult one = render_golden(f, vol, 1), three = render_golden(f, vol, 3);
      ASSERT_EQ(one.base_plane.pixels.size(), three.base_plane.pixels.size());
      EXPECT_EQ(0, std::memcmp(one.base_plane.pixels.data(), three.base_plane.pixels.data(),
                               one.base_plane.pixels.size() * sizeof(arith::Rgba)));
      EXPECT_EQ(one.stats.samples, three.stats.samples);
      EXPECT_EQ(one.stats.composited, three.stats.composited);
    }
  }
}

TEST(GoldenClosedForm, ZeroGradientShadesAmbientOnlyWithoutNaN) {
  const double a = 0.1, col[3] = {0.8, 0.6, 0.4};
  const Volume vol = load_volume("builtin:constant?dims=10x12x9&bits=12&value=3000");
  for (const Vec3d& d : test_directions(3, 61)) {
    for (GradientEstimator est : {GradientEstimator::SampleGrid, GradientEstimator::VoxelInterpolated}) {
      SCOPED_TRACE(dir_text(d) + " " + to_string(est));
      Scene s = scene_for(d);
      s.classification.points = constant_tf(col[0], col[1], col[2], a);
      s.shading.enabled = true;
      s.shading.ambient = 0.25;
      s.sampling.gradient = est;
      const test::Rendered r = test::render(s, vol);
      EXPECT_FALSE(test::any_nan(r.golden.base_plane));
      EXPECT_FALSE(test::any_nan(r.final_image));
      // No diffuse or specular term: each sample is ambient x its colour.
      for (const arith::Rgba& p : r.golden.base_plane.pixels) {
        ASSERT_NEAR(p.r, 0.25 * col[0] * p.a, 1e-6);
        ASSERT_NEAR(p.g, 0.25 * col[1] * p.a, 1e-6);
        ASSERT_NEAR(p.b, 0.25 * col[2] * p.a, 1e-6);
      }
    }
  }
}

}  // namespace
}  // namespace vpsim
