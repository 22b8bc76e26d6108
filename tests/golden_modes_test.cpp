// The golden's optional modes, each against a property that a broken
// implementation would violate: nearest-neighbour interpolation,
// pre-classification, preintegrated classification, gradient-magnitude
// modulation, early ray termination, supersampling limits, and crop with
// clip planes together. Every test says what breakage it catches.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "golden/input/errors.h"
#include "golden/ray_template.h"
#include "golden/arith/transfer.h"
#include "tests/reference/image_order.h"
#include "tests/test_util.h"

namespace vpsim {
namespace {

using arith::kOne;

using test::constant_tf;
using test::in_volume;
using test::normalized;
using test::sample_position;

// Oblique views with principal axes +z, -x, +y, -z (in that order).
const std::vector<Vec3d> kOblique = {normalized({0.3, -0.5, 0.8}), normalized({-0.8, 0.35, 0.3}),
                                     normalized({0.4, 0.75, -0.45}), normalized({-0.25, -0.4, -0.85})};
const std::vector<Vec3d> kAxes = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

std::string dir_text(const Vec3d& d) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "direction (%.3f, %.3f, %.3f)", d[0], d[1], d[2]);
  return buf;
}

Scene scene_for(const Vec3d& direction, int size = 48) { return test::unshaded_view(direction, size, {0.1, 0.2, 0.3}); }


bool bit_identical(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height &&
         std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(arith::Rgba)) == 0;
}

double max_abs_diff(const Image& a, const Image& b, bool with_alpha = true) {
  double m = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    const arith::Rgba &p = a.pixels[i], &q = b.pixels[i];
    m = std::max({m, double(std::abs(p.r - q.r)), double(std::abs(p.g - q.g)), double(std::abs(p.b - q.b))});
    if (with_alpha) m = std::max(m, double(std::abs(p.a - q.a)));
  }
  return m;
}

double max_alpha(const Image& a) {
  double m = 0;
  for (const arith::Rgba& p : a.pixels) m = std::max<double>(m, p.a);
  return m;
}

int nonzero_pixels(const Image& a) {
  int n = 0;
  for (const arith::Rgba& p : a.pixels) n += (p.r != 0 || p.g != 0 || p.b != 0 || p.a != 0);
  return n;
}

double psnr_final(const test::Rendered& a, const test::Rendered& b) {
  return test::psnr(test::rgb_of(a.final_image), test::rgb_of(b.final_image));
}

// α' = 1 - (1 - α)^(Δ/Δ0) for the frame's Δ, Δ0 the smallest spacing.
double corrected(double a, const FrameSetup& f, const Volume& vol) {
  const double d0 = std::min({vol.spacing[0], vol.spacing[1], vol.spacing[2]});
  return 1 - std::pow(1 - a, f.sample_spacing_mm / d0);
}

// A smooth test signal: a Gaussian blob, off-centre, 12 bits.
Volume gaussian_blob(int n) {
  const double c[3] = {0.47 * (n - 1), 0.52 * (n - 1), 0.5 * (n - 1)}, s = 0.22 * n;
  return test::make_volume({n, n, n}, {1, 1, 1}, 12, [&](int x, int y, int z) {
    const double r2 = (x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]) + (z - c[2]) * (z - c[2]);
    return 4095 * std::exp(-r2 / (2 * s * s));
  });
}

// ===========================================================================
// 1. Nearest-neighbour interpolation

// Viewed exactly along an axis there is no shear: every weight is 0 in both
// modes and the nearest voxel is the floor voxel, so the base planes must be
// the same bits (shaded, both gradient estimators, a noise volume so that any
// other voxel choice shows). Catches: nearest rounding to the wrong voxel
// (e.g. an off-by-one or a sign error in the half-up rounding), a different
// sample range or plane count, or a nearest path that shades/classifies
// differently from the trilinear one.
TEST(NearestInterpolation, AxisViewsEqualTrilinearBitForBit) {
  const Volume vol = load_volume("builtin:noise?dims=13x11x9&bits=12&seed=3");
  for (const Vec3d& d : kAxes) {
    for (GradientEstimator est : {GradientEstimator::SampleGrid, GradientEstimator::VoxelInterpolated}) {
      SCOPED_TRACE(dir_text(d) + " " + to_string(est));
      Scene s = scene_for(d);
      s.classification.points = test::ramp_tf(0.2, 0.9, 0.3);
      s.shading.enabled = true;
      s.sampling.gradient = est;
      const FrameSetup tri = make_frame(s, vol);
      s.sampling.interpolation = Interpolation::Nearest;
      const FrameSetup nn = make_frame(s, vol);
      ASSERT_EQ(tri.offset_d[0], 0);
      ASSERT_EQ(tri.offset_d[1], 0);
      ASSERT_EQ(nn.planes, tri.planes);
      ASSERT_EQ(nn.interpolation, Interpolation::Nearest);
      const GoldenResult a = render_golden(tri, vol, 1), b = render_golden(nn, vol, 1);
      EXPECT_TRUE(bit_identical(a.base_plane, b.base_plane));
      EXPECT_EQ(a.stats.samples, b.stats.samples);
      EXPECT_GT(max_alpha(a.base_plane), 0.5);  // not a comparison of empty images
    }
  }
}

// Oblique views: every nearest sample is exactly a voxel of the volume, the
// one at the 26-connected template position (u + di, v + dj, t = p), and that
// voxel is the one nearest to the sample's true position (within half a voxel
// on every axis, so the template itself is checked too). A sample exists
// exactly where its template voxel lies in the volume. Catches: nearest that
// still interpolates (non-integer values), floor instead of round-half-up,
// template and sampler disagreeing, a wrong inside range at the edges.
TEST(NearestInterpolation, SamplesAreTheNearestTemplateVoxels) {
  const Volume vol = load_volume("builtin:noise?dims=14x12x10&bits=12&seed=5");
  for (const Vec3d& d : kOblique) {
    SCOPED_TRACE(dir_text(d));
    Scene s = scene_for(d);
    s.sampling.interpolation = Interpolation::Nearest;
    const FrameSetup f = make_frame(s, vol);
    ASSERT_EQ(f.planes, f.pdims[2]);
    ASSERT_TRUE(f.offset_d[0] != 0 && f.offset_d[1] != 0);  // sheared on both axes
    const SampleProber probe(f, vol);
    uint64_t inside = 0, off_grid = 0;
    for (int p = 0; p < f.planes; ++p) {
      const auto [di, dj] = template_offset(f, p);
      for (int v = 0; v < f.base_height; ++v)
        for (int u = 0; u < f.base_width; ++u) {
          const int i = u + di, j = v + dj;
          const bool expect_inside = i >= 0 && i < f.pdims[0] && j >= 0 && j < f.pdims[1];
          const SampleProbe pr = probe(u, v, p);
          ASSERT_EQ(pr.inside, expect_inside) << "sample " << u << "," << v << "," << p;
          if (!pr.inside) continue;
          ++inside;
          ASSERT_EQ(pr.value, std::floor(pr.value)) << "not a voxel value: " << u << "," << v << "," << p;
          ASSERT_EQ(pr.value, float(vol.voxels[size_t(f.voxel_index(i, j, p))])) << u << "," << v << "," << p;
          // The voxel's object position against the sample's.
          const auto x = sample_position(f, u, v, p);
          const auto c = f.object_position(int64_t(i) * kOne, int64_t(j) * kOne, int64_t(p) * kOne);
          for (int a = 0; a < 3; ++a) ASSERT_LE(std::abs(x[a] - c[a]), 0.5) << "axis " << a;
          for (int a = 0; a < 3; ++a) off_grid += x[a] != std::round(x[a]);
        }
    }
    EXPECT_GT(off_grid, inside / 2);  // the positions really are fractional
    EXPECT_EQ(render_golden(f, vol, 1).stats.samples, inside);
  }
}

// On Marschner–Lobb (band-limited, its ripple near the Nyquist limit) with
// a soft TF, nearest is a coarse approximation of trilinear: close
// (>= 25 dB; measured 29.5..33 dB) but visibly not the same image (< 45 dB;
// a Gaussian blob, too smooth to tell them apart, gives 53..60 dB).
// Catches: a nearest mode that is silently ignored (identical images), or
// one so wrong that the image falls apart (below 25 dB); the exact voxel
// choice is held by the two tests above.
TEST(NearestInterpolation, CloseToTrilinearButNotEqual) {
  const Volume vol = load_volume("builtin:marschner-lobb?n=32&bits=12");
  for (const Vec3d& d : {kOblique[0], kOblique[1], kOblique[2]}) {
    SCOPED_TRACE(dir_text(d));
    Scene s = scene_for(d, 64);
    s.classification.points = test::ramp_tf(0.05, 1.0, 0.3);
    s.shading.enabled = true;
    const test::Rendered tri = test::render(s, vol);
    s.sampling.interpolation = Interpolation::Nearest;
    const test::Rendered nn = test::render(s, vol);
    const double db = psnr_final(tri, nn);
    std::printf("  nearest vs trilinear %s: %.2f dB\n", dir_text(d).c_str(), db);
    EXPECT_GE(db, 25);
    EXPECT_LT(db, 45);
    EXPECT_FALSE(bit_identical(tri.golden.base_plane, nn.golden.base_plane));
  }
}

// ===========================================================================
// 2. Pre-classification

// A TF linear in value on all four associated channels (rgb = 1, α linear,
// no opacity correction: the table holds (α, α, α, α) with α ∝ value) commutes
// with interpolation, so pre- and post-classification agree to rounding on
// any volume (noise here), shaded or not, at S = 1 and 2. Catches:
// pre-classification interpolating with the wrong weights, the wrong voxels
// (an off-by-one, slices t and t+1 swapped), a wrong per-voxel lookup scale.
TEST(PreClassification, LinearTfCommutesWithInterpolation) {
  const Volume vol = load_volume("builtin:noise?dims=20x17x15&bits=12&seed=11");
  std::vector<Vec3d> dirs = kOblique;
  dirs.push_back({0, 0, 1});
  for (const Vec3d& d : dirs) {
    for (int S : {1, 2}) {
      for (bool shading : {false, true}) {
        SCOPED_TRACE(dir_text(d) + " S=" + std::to_string(S) + (shading ? " shaded" : ""));
        Scene s = scene_for(d);
        s.classification.points = {{0, 1, 1, 1, 0}, {1, 1, 1, 1, 0.12}};
        s.classification.opacity_correction = false;
        s.shading.enabled = shading;
        s.sampling.supersampling = S;
        const test::Rendered post = test::render(s, vol);
        s.classification.order = ClassifyOrder::Pre;
        const test::Rendered pre = test::render(s, vol);
        EXPECT_LE(max_abs_diff(post.golden.base_plane, pre.golden.base_plane), 1e-5);
        EXPECT_GT(max_alpha(post.golden.base_plane), 0.5);
      }
    }
  }
}

// A ramp along x (voxel values 500 + 100 i, 12 bits) and a TF that is
// opaque only in a spike between two consecutive voxel values (1620..1680,
// the voxels are 1600 and 1700): a slab 0.6 voxel thick in space. Every voxel
// classifies to exactly 0, so pre-classification must render nothing at all,
// while post-classification finds the spike in the interpolated values; at
// S = 4 post agrees with the image-order reference (post-classified, fine
// steps) at >= 28 dB (measured 35..39) and pre is >= 8 dB worse (measured
// ~20 dB: the bare background). Catches: a Pre mode that is really post
// (classifying interpolated values), any leak of non-zero colour from
// transparent voxels, and a post path that has lost the shell.
TEST(PreClassification, SpikeBetweenVoxelValuesIsMissed) {
  const Volume vol = load_volume("builtin:ramp?dims=24x20x18&bits=12&c0=500&gx=100&gy=0&gz=0");
  const double lo = 1620 / 4095.0, mid = 1650 / 4095.0, hi = 1680 / 4095.0;
  for (const Vec3d& d : {normalized({0.35, 0.2, 0.9}), normalized({0.5, 0.8, -0.3}), kOblique[3]}) {
    for (int S : {1, 4}) {
      SCOPED_TRACE(dir_text(d) + " S=" + std::to_string(S));
      Scene s = scene_for(d, 64);
      s.classification.points = {{0, 1, 0.8, 0.5, 0}, {lo, 1, 0.8, 0.5, 0}, {mid, 1, 0.8, 0.5, 0.6},
                                 {hi, 1, 0.8, 0.5, 0}, {1, 1, 0.8, 0.5, 0}};
      s.sampling.supersampling = S;
      const test::Rendered post = test::render(s, vol);
      Scene pre_scene = s;
      pre_scene.classification.order = ClassifyOrder::Pre;
      const test::Rendered pre = test::render(pre_scene, vol);
      EXPECT_EQ(nonzero_pixels(pre.golden.base_plane), 0);
      EXPECT_EQ(pre.golden.stats.composited, post.golden.stats.composited);
      EXPECT_GT(max_alpha(post.golden.base_plane), 0.3);
      EXPECT_GT(nonzero_pixels(post.golden.base_plane), 80);
      EXPECT_LT(psnr_final(pre, post), 25);
      if (S == 4) {
        const ref::Image reference = ref::render(s, vol);
        const double post_ref = test::psnr(test::rgb_of(post.final_image), reference.rgb);
        const double pre_ref = test::psnr(test::rgb_of(pre.final_image), reference.rgb);
        std::printf("  spike slab %s: post/ref %.2f dB, pre/ref %.2f dB\n", dir_text(d).c_str(), post_ref, pre_ref);
        EXPECT_GE(post_ref, 28);
        EXPECT_GT(post_ref, pre_ref + 8);
      }
    }
  }
}

// The same on a generic geometry: a thin spherical shell, from a radial
// distance field (value 0.5 on the sphere, 0.05 per voxel across it) and a
// TF spike at 0.5 (±0.02: the shell is 0.8 voxel thick). Voxels land in the
// spike only here and there, so pre-classification renders a blotchy,
// fainter shell: it differs markedly from post (< 31 dB; measured 28..29),
// and against the image-order reference post is better by > 2.5 dB
// (measured 3.3..5.6). Catches: pre equal to post (no difference, no gap),
// and a post path that classifies voxels rather than samples.
TEST(PreClassification, ThinShellPostBeatsPreAgainstTheReference) {
  const int n = 40;
  const double c[3] = {19.3, 19.6, 19.5};
  const Volume vol = test::make_volume({n, n, n}, {1, 1, 1}, 12, [&](int x, int y, int z) {
    const double r = std::sqrt((x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]) + (z - c[2]) * (z - c[2]));
    return 4095 * (0.5 + 0.05 * (r - 12.3));
  });
  for (const Vec3d& d : {kOblique[0], kOblique[2]}) {
    SCOPED_TRACE(dir_text(d));
    Scene s = scene_for(d, 64);
    s.classification.points = {{0, 1, 0.8, 0.5, 0}, {0.48, 1, 0.8, 0.5, 0}, {0.5, 1, 0.8, 0.5, 0.9},
                               {0.52, 1, 0.8, 0.5, 0}, {1, 1, 0.8, 0.5, 0}};
    s.sampling.supersampling = 4;
    const ref::Image reference = ref::render(s, vol);
    const test::Rendered post = test::render(s, vol);
    s.classification.order = ClassifyOrder::Pre;
    const test::Rendered pre = test::render(s, vol);
    const double pre_post = psnr_final(pre, post);
    const double post_ref = test::psnr(test::rgb_of(post.final_image), reference.rgb);
    const double pre_ref = test::psnr(test::rgb_of(pre.final_image), reference.rgb);
    std::printf("  thin shell %s: pre/post %.2f dB, post/ref %.2f dB, pre/ref %.2f dB\n", dir_text(d).c_str(),
                pre_post, post_ref, pre_ref);
    EXPECT_LT(pre_post, 31);
    EXPECT_GT(post_ref, pre_ref + 2.5);
  }
}

// ===========================================================================
// 3. Preintegrated classification

// A constant volume: every segment has front = back = v, whose table entry
// is the opacity-corrected α' of post-classification, and the first sample
// of a ray has no segment, so a ray with n samples has A = 1 - (1 - α')^(n-1)
// and colour rgb·A. Catches: compositing the first sample (n instead of
// n - 1), a preintegration table without opacity correction (anisotropic
// spacing and S = 2 change Δ/Δ0), a wrong value scale into the table.
TEST(Preintegrated, ConstantVolumeSkipsTheFirstSample) {
  const auto tf = test::ramp_tf(0.2, 0.9, 0.4);
  const auto c = evaluate_tf(tf, 0.6);  // the voxel value 153 of 255
  for (const char* spec : {"builtin:constant?dims=12x10x14&bits=8&value=153",
                           "builtin:constant?dims=11x13x9&bits=8&value=153&spacing=1,1.5,0.75"}) {
    const Volume vol = load_volume(spec);
    std::vector<Vec3d> dirs = kOblique;
    dirs.push_back({0, -1, 0});
    for (const Vec3d& d : dirs) {
      for (int S : {1, 2}) {
        SCOPED_TRACE(std::string(spec) + " " + dir_text(d) + " S=" + std::to_string(S));
        Scene s = scene_for(d);
        s.classification.points = tf;
        s.classification.order = ClassifyOrder::Preintegrated;
        s.sampling.supersampling = S;
        const test::Rendered r = test::render(s, vol);
        const FrameSetup& f = r.frame;
        const SampleProber probe(f, vol);
        const double ac = corrected(c[3], f, vol);
        int long_rays = 0;
        for (int v = 0; v < f.base_height; ++v)
          for (int u = 0; u < f.base_width; ++u) {
            int n = 0;
            for (int p = 0; p < f.planes; ++p) n += probe(u, v, p).inside;
            const double A = n > 1 ? 1 - std::pow(1 - ac, n - 1) : 0;
            long_rays += n > 3;
            const arith::Rgba& px = r.golden.base_plane.at(u, v);
            ASSERT_NEAR(px.a, A, 1e-5) << "ray " << u << "," << v << " n=" << n;
            ASSERT_NEAR(px.r, c[0] * A, 1e-5) << "ray " << u << "," << v;
            ASSERT_NEAR(px.g, c[1] * A, 1e-5) << "ray " << u << "," << v;
            ASSERT_NEAR(px.b, c[2] * A, 1e-5) << "ray " << u << "," << v;
          }
        EXPECT_GT(long_rays, 50);
      }
    }
  }
}

// Marschner–Lobb (n = 41) with a thin-shell TF (a spike of α 0.9 at 0.5,
// ±0.02): at one sample per slice post-classification misses the shell
// wherever consecutive samples step over it; preintegration integrates the
// TF over every segment, so at S = 1 it is markedly closer to a
// post-classified S = 8 render (the converged answer) than post at S = 1 is
// (> 4 dB; measured 5.8..8.8), and at S = 8 both agree (>= 40 dB; measured
// ~44). Catches: a preintegration table that is only its diagonal (point
// samples), segments to the wrong neighbour, a table that integrates the
// wrong TF or with the wrong segment length (fails the S = 8 agreement).
TEST(Preintegrated, AtOneSamplePerSliceApproachesPostAtEight) {
  const Volume vol = load_volume("builtin:marschner-lobb?n=41&bits=12");
  for (const Vec3d& d : {kOblique[0], kOblique[1], kOblique[2]}) {
    SCOPED_TRACE(dir_text(d));
    Scene s = scene_for(d, 64);
    s.classification.points = {{0, 1, 0.85, 0.6, 0}, {0.48, 1, 0.85, 0.6, 0}, {0.5, 1, 0.85, 0.6, 0.9},
                               {0.52, 1, 0.85, 0.6, 0}, {1, 1, 0.85, 0.6, 0}};
    s.sampling.supersampling = 8;
    const test::Rendered post8 = test::render(s, vol);
    s.sampling.supersampling = 1;
    const test::Rendered post1 = test::render(s, vol);
    s.classification.order = ClassifyOrder::Preintegrated;
    const test::Rendered pre1 = test::render(s, vol);
    s.sampling.supersampling = 8;
    const test::Rendered pre8 = test::render(s, vol);
    const double post_db = psnr_final(post1, post8), preint_db = psnr_final(pre1, post8);
    const double converged_db = psnr_final(pre8, post8);
    std::printf("  thin shell %s vs post S=8: post S=1 %.2f dB, preintegrated S=1 %.2f dB, S=8 %.2f dB\n",
                dir_text(d).c_str(), post_db, preint_db, converged_db);
    EXPECT_GT(preint_db, post_db + 4);
    EXPECT_GE(converged_db, 40);
  }
}

// Segments have a direction: a ramp along z (voxel values 0, 20, 40, ...)
// seen exactly along +z and -z, and a TF with an opaque red band just below
// 110 and an opaque blue band just above it. Every segment runs between
// consecutive voxels, and the one from 100 to 120 crosses both bands: seen
// from +z the red band is in front and hides the blue one, seen from -z the
// blue one is. Preintegration at S = 1 must put the same colour in front as
// post-classification at S = 8. Catches: the table's [back][front] indices
// swapped in the lookup or the build (the segment integrated back to front).
TEST(Preintegrated, SegmentsAreIntegratedFrontToBack) {
  const Volume vol = load_volume("builtin:ramp?dims=6x5x12&bits=8&c0=0&gx=0&gy=0&gz=20");
  const double v = 1 / 255.0;
  const std::vector<TfPoint> tf = {{0, 1, 0, 0, 0},          {99 * v, 1, 0, 0, 0},    {100 * v, 1, 0, 0, 0.9},
                                   {109.9 * v, 1, 0, 0, 0.9}, {110.1 * v, 0, 0, 1, 0.9}, {120 * v, 0, 0, 1, 0.9},
                                   {121 * v, 0, 0, 1, 0},     {1, 0, 0, 1, 0}};
  for (double dz : {1.0, -1.0}) {
    SCOPED_TRACE(dz > 0 ? "from -z toward +z" : "from +z toward -z");
    Scene s = scene_for({0, 0, dz});
    s.classification.points = tf;
    s.sampling.supersampling = 8;
    const test::Rendered post8 = test::render(s, vol);
    s.sampling.supersampling = 1;
    s.classification.order = ClassifyOrder::Preintegrated;
    const test::Rendered pre1 = test::render(s, vol);
    int rays = 0;
    double worst = 0;
    for (int y = 0; y < pre1.golden.base_plane.height; ++y)
      for (int x = 0; x < pre1.golden.base_plane.width; ++x) {
        const arith::Rgba &p = pre1.golden.base_plane.at(x, y), &q = post8.golden.base_plane.at(x, y);
        if (q.a == 0) continue;
        ++rays;
        const float front = dz > 0 ? p.r : p.b, back = dz > 0 ? p.b : p.r;
        ASSERT_GT(front, 2 * back) << "ray " << x << "," << y << ": the band behind shows through";
        ASSERT_NEAR(p.r, q.r, 0.05) << "ray " << x << "," << y;
        ASSERT_NEAR(p.b, q.b, 0.05) << "ray " << x << "," << y;
        ASSERT_NEAR(p.a, q.a, 0.02) << "ray " << x << "," << y;
        worst = std::max({worst, double(std::abs(p.r - q.r)), double(std::abs(p.b - q.b))});
        if (rays == 1) std::printf("  ray colour: preintegrated S=1 (%.3f, %.3f, %.3f), post S=8 (%.3f, %.3f, %.3f)\n",
                                   p.r, p.b, p.a, q.r, q.b, q.a);
      }
    std::printf("  largest colour difference %.4f\n", worst);
    EXPECT_EQ(rays, 30);
  }
}

// Preintegration needs segments in front-to-back order: every other mode is
// an InputError, from the scene loader and from make_frame alike.
// Catches: the validation being lost in either place (a back-to-front render
// would read segments backwards).
TEST(Preintegrated, RequiresFrontToBack) {
  for (const char* mode : {"back-to-front", "mip", "minip", "lmip"}) {
    SCOPED_TRACE(mode);
    EXPECT_THROW(parse_scene("", "<test>", {"classification.order=preintegrated", std::string("compositing.mode=") + mode}),
                 InputError);
  }
  EXPECT_NO_THROW(parse_scene("", "<test>", {"classification.order=preintegrated", "compositing.mode=front-to-back"}));
  const Volume vol = load_volume("builtin:marschner-lobb?n=12&bits=8");
  Scene s = scene_for(kOblique[0]);
  s.classification.order = ClassifyOrder::Preintegrated;
  s.classification.preintegration_size = 16;
  EXPECT_NO_THROW(make_frame(s, vol));
  for (CompositeMode m : {CompositeMode::BackToFront, CompositeMode::Mip}) {
    s.compositing.mode = m;
    EXPECT_THROW(make_frame(s, vol), InputError) << to_string(m);
  }
}

// ===========================================================================
// 4. Gradient-magnitude modulation

// Step with threshold 0: every |∇| >= 0, factor 1, and a factor of 1 on
// opacity, diffuse and specular changes no bit. A ball on a zero background
// has many samples with |∇| = 0 exactly (inside and outside), all visible
// under a constant TF. Catches: `>` instead of `>=` (zero-gradient samples
// vanish), a factor that is not exactly 1, modulation touching ambient.
TEST(GradientModulation, StepAtZeroIsOff) {
  const Volume ball = load_volume("builtin:sphere?n=24&bits=8&value=0.8&r=0.6");
  const Volume ml = load_volume("builtin:marschner-lobb?n=24&bits=12");
  for (const Volume* vol : {&ball, &ml}) {
    for (const Vec3d& d : {kOblique[0], kOblique[3]}) {
      for (bool shading : {true, false}) {
        SCOPED_TRACE(vol->source + " " + dir_text(d) + (shading ? " shaded" : ""));
        Scene s = scene_for(d);
        s.classification.points = constant_tf(0.9, 0.7, 0.5, 0.2);
        s.shading.enabled = shading;
        const GoldenResult off = render_golden(make_frame(s, *vol), *vol, 1);
        auto& gm = s.classification.gradient_modulation;
        gm.mode = GmMode::Step;
        gm.threshold = 0;
        gm.opacity = gm.diffuse = gm.specular = true;
        const GoldenResult step = render_golden(make_frame(s, *vol), *vol, 1);
        EXPECT_TRUE(bit_identical(off.base_plane, step.base_plane));
        EXPECT_GT(max_alpha(off.base_plane), 0.5);
      }
    }
  }
}

// The largest |∇| over every sample (from the golden's own probe, in
// normalised value per mm): a step just above it removes every sample (the
// base plane is exactly transparent), a step just below keeps some. Both
// ways, on isotropic and anisotropic spacing, so the threshold's units
// (normalised value per mm -> raw units per mm) are pinned to 0.1%.
// Catches: a step that is ignored, a threshold not scaled by the voxel
// range or compared with a gradient in voxel rather than mm units.
TEST(GradientModulation, StepAboveEveryMagnitudeIsTransparent) {
  for (const char* spec : {"builtin:marschner-lobb?n=20&bits=12", "builtin:marschner-lobb?n=20&bits=12&spacing=0.8,1.25,1"}) {
    const Volume vol = load_volume(spec);
    for (const Vec3d& d : {kOblique[0], kOblique[2]}) {
      SCOPED_TRACE(std::string(spec) + " " + dir_text(d));
      Scene s = scene_for(d);
      s.classification.points = constant_tf(0.9, 0.7, 0.5, 0.3);
      s.shading.enabled = true;
      const FrameSetup f = make_frame(s, vol);
      const SampleProber probe(f, vol);
      double gmax = 0;
      for (int p = 0; p < f.planes; ++p)
        for (int v = 0; v < f.base_height; ++v)
          for (int u = 0; u < f.base_width; ++u) {
            const SampleProbe pr = probe(u, v, p);
            if (!pr.inside) continue;
            const auto& g = pr.gradient_object;
            gmax = std::max(gmax, std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) / vol.max_value());
          }
      ASSERT_GT(gmax, 0);
      auto& gm = s.classification.gradient_modulation;
      gm.mode = GmMode::Step;
      gm.threshold = gmax * 1.001;
      const test::Rendered above = test::render(s, vol);
      EXPECT_EQ(nonzero_pixels(above.golden.base_plane), 0);
      EXPECT_EQ(above.golden.stats.composited, above.golden.stats.samples);  // removed by modulation, not crop
      gm.threshold = gmax / 1.001;
      const test::Rendered below = test::render(s, vol);
      EXPECT_GT(nonzero_pixels(below.golden.base_plane), 0);
    }
  }
}

// A linear ramp has the exact gradient everywhere in its interior; a crop to
// [2, N-3]^3 keeps only interior samples (face samples see the edge
// extension's halved differences). A modulation table linear in |∇| with
// factor f at the ramp's |∇| then scales every kept sample's opacity by f,
// so with a constant TF a ray of n kept samples has A = 1 - (1 - f α')^n.
// Catches: a table lookup with the wrong scale (units, spacing), modulation
// not applied to opacity, applied twice, or to alpha but not colour.
TEST(GradientModulation, TableFactorScalesOpacityOnARamp) {
  const int g[3] = {2, -3, 1};
  const double f_expect = 0.4, a = 0.2, col[3] = {0.9, 0.6, 0.3};
  for (const std::array<double, 3> sp : {std::array<double, 3>{1, 1, 1}, std::array<double, 3>{0.8, 1.25, 2}}) {
    char spec[160];
    std::snprintf(spec, sizeof spec, "builtin:ramp?n=16&bits=8&c0=100&gx=2&gy=-3&gz=1&spacing=%g,%g,%g", sp[0], sp[1],
                  sp[2]);
    const Volume vol = load_volume(spec);
    double g0 = 0;  // |∇|, normalised value per mm
    for (int k = 0; k < 3; ++k) g0 += (g[k] / sp[k]) * (g[k] / sp[k]);
    g0 = std::sqrt(g0) / 255;
    for (const Vec3d& d : kOblique) {
      for (GradientEstimator est : {GradientEstimator::SampleGrid, GradientEstimator::VoxelInterpolated}) {
        SCOPED_TRACE(std::string(spec) + " " + dir_text(d) + " " + to_string(est));
        Scene s = scene_for(d);
        s.classification.points = constant_tf(col[0], col[1], col[2], a);
        s.sampling.gradient = est;
        s.crop.enabled = true;
        s.crop.preset = CropPreset::SubVolume;
        s.crop.x = s.crop.y = s.crop.z = {2, 13};
        const test::Rendered off = test::render(s, vol);
        auto& gm = s.classification.gradient_modulation;
        gm.mode = GmMode::Table;
        gm.points = {{0, 0}, {g0 / f_expect, 1}};
        const test::Rendered r = test::render(s, vol);
        const FrameSetup& f = r.frame;
        const double ac = corrected(a, f, vol);
        int modulated = 0;
        for (int v = 0; v < f.base_height; ++v)
          for (int u = 0; u < f.base_width; ++u) {
            int n = 0;
            for (int p = 0; p < f.planes; ++p) {
              const auto x = sample_position(f, u, v, p);
              bool kept = true;
              for (int k = 0; k < 3; ++k) kept = kept && x[k] >= 2 && x[k] <= 13;
              n += kept;
            }
            const double A = 1 - std::pow(1 - f_expect * ac, n), A_off = 1 - std::pow(1 - ac, n);
            const arith::Rgba& px = r.golden.base_plane.at(u, v);
            ASSERT_NEAR(px.a, A, 1e-5) << "ray " << u << "," << v << " n=" << n;
            ASSERT_NEAR(px.r, col[0] * A, 1e-5) << "ray " << u << "," << v;
            ASSERT_NEAR(px.b, col[2] * A, 1e-5) << "ray " << u << "," << v;
            ASSERT_NEAR(off.golden.base_plane.at(u, v).a, A_off, 1e-5) << "ray " << u << "," << v;
            modulated += A_off - A > 0.05;
          }
        EXPECT_GT(modulated, 30);
      }
    }
  }
}

// Modulating only the diffuse (or only the specular) term by a constant
// factor m is the same as scaling that Phong coefficient by m: opacity is
// untouched (alpha bit-identical to no modulation) and colour changes
// (> 0.02 somewhere).
// Catches: the diffuse/specular flags ignored (colour unchanged), applied to
// opacity (alpha changes), to ambient as well, or to the other term.
TEST(GradientModulation, DiffuseOrSpecularOnlyChangesColour) {
  const Volume vol = gaussian_blob(24);  // normals in every direction: highlights from any view
  const double m = 0.35;
  for (const Vec3d& d : {kOblique[0], kOblique[1]}) {
    for (int which = 0; which < 3; ++which) {  // diffuse, specular, both
      SCOPED_TRACE(dir_text(d) + " case " + std::to_string(which));
      Scene s = scene_for(d);
      s.classification.points = test::ramp_tf(0.05, 1.0, 0.3);
      s.shading.enabled = true;
      s.shading.specular = 0.6;
      s.shading.exponent = 10;
      Light head, side;
      head.color = {0.6, 0.6, 0.6};
      side.direction = normalized({0.5, 0.6, 0.6});
      side.color = {0.4, 0.3, 0.2};
      s.shading.lights = {head, side};
      const GoldenResult off = render_golden(make_frame(s, vol), vol, 1);
      Scene scaled = s;
      if (which != 1) scaled.shading.diffuse *= m;
      if (which != 0) scaled.shading.specular *= m;
      const GoldenResult coeff = render_golden(make_frame(scaled, vol), vol, 1);
      auto& gm = s.classification.gradient_modulation;
      gm.mode = GmMode::Table;
      gm.points = {{0, m}, {1, m}};
      gm.opacity = false;
      gm.diffuse = which != 1;
      gm.specular = which != 0;
      const GoldenResult mod = render_golden(make_frame(s, vol), vol, 1);
      for (size_t i = 0; i < off.base_plane.pixels.size(); ++i)
        ASSERT_EQ(off.base_plane.pixels[i].a, mod.base_plane.pixels[i].a) << "pixel " << i;
      EXPECT_LE(max_abs_diff(mod.base_plane, coeff.base_plane), 1e-5);
      EXPECT_GT(max_abs_diff(mod.base_plane, off.base_plane, false), 0.02);
    }
  }
}

// ===========================================================================
// 5. Early ray termination

// Front-to-back with termination at 0.99 on an opaque scene (unshaded, so
// each sample's colour is at most its opacity): a ray whose full opacity
// stays below 0.99 is bit-identical; a ray that reaches it stops at
// A >= 0.99, and what it misses is at most 1 - A <= 0.01 per channel.
// Fewer samples reach compositing (stats.composited counts samples after the
// termination test); stats.samples is unchanged. Catches: termination
// ignored (no fewer samples), stopping before the threshold, stopping rays
// that never reach it, or losing colour beyond the bound.
TEST(EarlyTermination, StopsAtTheThresholdAndChangesLittle) {
  const Volume vol = load_volume("builtin:marschner-lobb?n=32&bits=12");
  for (const Vec3d& d : {kOblique[0], kOblique[1], kOblique[2]}) {
    for (int S : {1, 2}) {
      SCOPED_TRACE(dir_text(d) + " S=" + std::to_string(S));
      Scene s = scene_for(d);
      s.sampling.supersampling = S;  // default TF: opaque isosurface, α 0.9
      const test::Rendered off = test::render(s, vol);
      s.compositing.early_termination = 0.99;
      const test::Rendered ert = test::render(s, vol);
      int stopped = 0;
      for (size_t i = 0; i < off.golden.base_plane.pixels.size(); ++i) {
        const arith::Rgba &o = off.golden.base_plane.pixels[i], &e = ert.golden.base_plane.pixels[i];
        if (o.a < 0.99f) {
          ASSERT_TRUE(std::memcmp(&o, &e, sizeof o) == 0) << "pixel " << i << " never reaches 0.99";
          continue;
        }
        ASSERT_GE(e.a, 0.99f) << "pixel " << i;
        ASSERT_LE(e.a, o.a) << "pixel " << i;
        const double missed = double(o.a) - double(e.a);
        ASSERT_LE(missed, 0.01 + 1e-6);
        for (double dc : {double(o.r) - e.r, double(o.g) - e.g, double(o.b) - e.b}) {
          ASSERT_GE(dc, -1e-6) << "pixel " << i;
          ASSERT_LE(dc, missed + 1e-6) << "pixel " << i;
        }
        stopped += std::memcmp(&o, &e, sizeof o) != 0;
      }
      EXPECT_GT(stopped, 100);
      EXPECT_LE(max_abs_diff(off.final_image, ert.final_image), 0.01 + 1e-5);
      EXPECT_EQ(ert.golden.stats.samples, off.golden.stats.samples);
      EXPECT_LT(ert.golden.stats.composited, off.golden.stats.composited);
      std::printf("  ERT 0.99 %s S=%d: composited %llu of %llu, %d rays changed\n", dir_text(d).c_str(), S,
                  (unsigned long long)ert.golden.stats.composited, (unsigned long long)off.golden.stats.composited,
                  stopped);
    }
  }
}

// Threshold 0 means off, not "stop at A >= 0": every sample is composited.
// Threshold 1 stops only once A = 1 exactly, after which compositing adds
// nothing: the same bits as 0, with fewer samples composited. Back-to-front
// ignores termination (its front samples come last). Catches: 0 read as a
// threshold (every ray stops after its first visible sample), termination
// changing the image where nothing more could be added, termination applied
// to back-to-front.
TEST(EarlyTermination, ZeroIsOffAndBackToFrontIgnoresIt) {
  const Volume vol = load_volume("builtin:marschner-lobb?n=24&bits=12");
  const Scene loaded = parse_scene("", "<test>", {"compositing.early_termination=0"});
  EXPECT_EQ(loaded.compositing.early_termination, 0);
  for (const Vec3d& d : {kOblique[0], kOblique[3]}) {
    SCOPED_TRACE(dir_text(d));
    Scene s = scene_for(d);
    s.classification.points = test::ramp_tf(0.3, 0.6, 1.0);
    s.compositing.early_termination = 0;
    const test::Rendered zero = test::render(s, vol);
    EXPECT_EQ(zero.golden.stats.composited, zero.golden.stats.samples);
    s.compositing.early_termination = 1;
    const test::Rendered one = test::render(s, vol);
    EXPECT_TRUE(bit_identical(zero.golden.base_plane, one.golden.base_plane));
    EXPECT_LT(one.golden.stats.composited, zero.golden.stats.composited);  // rays did reach A = 1
    s.compositing.early_termination = 1e-3;
    EXPECT_FALSE(bit_identical(zero.golden.base_plane, test::render(s, vol).golden.base_plane));

    s.compositing.mode = CompositeMode::BackToFront;
    s.compositing.early_termination = 0;
    const test::Rendered btf = test::render(s, vol);
    s.compositing.early_termination = 0.5;
    const test::Rendered btf_ert = test::render(s, vol);
    EXPECT_TRUE(bit_identical(btf.golden.base_plane, btf_ert.golden.base_plane));
    EXPECT_EQ(btf.golden.stats.composited, btf_ert.golden.stats.composited);
  }
}

// ===========================================================================
// 6. Supersampling

// Nearest needs S = 1 (its template has one voxel per slice): any other S is
// an InputError from the loader and from make_frame. S = 8 works: planes =
// (Nk - 1)·8 + 1 at t = p/8, Δ one eighth of the slice step along the ray,
// and a constant volume's rays the closed-form opacity. Catches: the check
// being lost, S = 8 mis-sized (plane count, step, fraction 2^16/8).
TEST(Supersampling, NearestNeedsOneAndEightWorks) {
  for (const char* S : {"2", "4", "8"}) {
    EXPECT_THROW(parse_scene("", "<test>", {"sampling.interpolation=nearest", std::string("sampling.supersampling=") + S}),
                 InputError)
        << S;
  }
  const Volume vol = load_volume("builtin:constant?dims=12x10x14&bits=8&spacing=1,1.25,0.8");
  {
    Scene s = scene_for(kOblique[0]);
    s.sampling.interpolation = Interpolation::Nearest;
    s.sampling.supersampling = 8;
    EXPECT_THROW(make_frame(s, vol), InputError);
  }
  const double a = 0.1;
  for (const Vec3d& d : kOblique) {
    SCOPED_TRACE(dir_text(d));
    Scene s = scene_for(d);
    s.classification.points = constant_tf(0.5, 0.6, 0.7, a);
    const FrameSetup f1 = make_frame(s, vol);
    s.sampling.supersampling = 8;
    const test::Rendered r = test::render(s, vol);
    const FrameSetup& f = r.frame;
    ASSERT_EQ(f.planes, (f.pdims[2] - 1) * 8 + 1);
    ASSERT_EQ(f.pos_k(8), kOne);
    ASSERT_EQ(f.frac_k(3), 3 * kOne / 8);
    EXPECT_NEAR(f.sample_spacing_mm, f1.sample_spacing_mm / 8, 1e-4 * f.sample_spacing_mm);
    const SampleProber probe(f, vol);
    const double ac = corrected(a, f, vol);
    for (int v = 0; v < f.base_height; ++v)
      for (int u = 0; u < f.base_width; ++u) {
        int n = 0;
        for (int p = 0; p < f.planes; ++p) n += probe(u, v, p).inside;
        ASSERT_NEAR(r.golden.base_plane.at(u, v).a, 1 - std::pow(1 - ac, n), 1e-5) << "ray " << u << "," << v;
      }
  }
}

// ===========================================================================
// 7. Crop and clip together

// (Several clip planes multiplying their falloff weights, and each of crop
// and clip alone, are proven in golden_closed_form_test.) Both at once: a
// sample counts only if the crop keeps it, and then with the product of the
// clip weights, so with a constant TF a ray has A = 1 - prod(1 - w α') over
// its crop-kept samples. Catches: crop ignored when clip planes are set (or
// the reverse), clip weights applied to cropped samples, weights of two
// planes not multiplied. The weights: test::clip_weight.
using test::clip_weight;

TEST(CropAndClip, CropSelectsAndClipWeightsMultiply) {
  const Volume vol = load_volume("builtin:constant?dims=14x12x16&bits=8&spacing=1,1.25,0.8");
  const auto plane = test::clip_plane;
  const std::vector<ClipPlane> clips = {plane({0.3, -0.5, 0.8}, -3, 7.5, ClipKeep::Inside, 3),
                                        plane({-0.6, 0.2, 0.4}, 0.5, std::nullopt, ClipKeep::Outside, 2.5)};
  const std::array<double, 2> bx{3, 10}, by{2.5, 8}, bz{4, 11};
  auto digit = [](double x, const std::array<double, 2>& b) { return x < b[0] ? 0 : (x <= b[1] ? 1 : 2); };
  const double a = 0.3, col[3] = {0.7, 0.8, 0.9};
  for (CropPreset preset : {CropPreset::Fence, CropPreset::InvertedCross}) {
    const unsigned mask = crop_preset_mask(preset);
    for (const Vec3d& d : kOblique) {
      SCOPED_TRACE(std::string(to_string(preset)) + " " + dir_text(d));
      Scene s = scene_for(d);
      s.classification.points = constant_tf(col[0], col[1], col[2], a);
      s.crop.enabled = true;
      s.crop.preset = preset;
      s.crop.x = bx;
      s.crop.y = by;
      s.crop.z = bz;
      s.clip = clips;
      const test::Rendered r = test::render(s, vol);
      const FrameSetup& f = r.frame;
      const double ac = corrected(a, f, vol);
      uint64_t inside = 0, cropped = 0, partial = 0, cut = 0;
      for (int v = 0; v < f.base_height; ++v)
        for (int u = 0; u < f.base_width; ++u) {
          double t = 1;
          for (int p = 0; p < f.planes; ++p) {
            const auto x = sample_position(f, u, v, p);
            if (!in_volume(vol, x)) continue;
            ++inside;
            const int bit = digit(x[0], bx) + 3 * digit(x[1], by) + 9 * digit(x[2], bz);
            if (!((mask >> bit) & 1u)) {
              ++cropped;
              continue;
            }
            const double w = clip_weight(clips, vol, x);
            partial += w > 0 && w < 1;
            cut += w == 0;
            t *= 1 - w * ac;
          }
          const arith::Rgba& px = r.golden.base_plane.at(u, v);
          ASSERT_NEAR(px.a, 1 - t, 1e-4) << "ray " << u << "," << v;
          ASSERT_NEAR(px.g, col[1] * (1 - t), 1e-4) << "ray " << u << "," << v;
        }
      EXPECT_EQ(r.golden.stats.samples, inside);
      EXPECT_LE(r.golden.stats.composited, inside - cropped);  // cropped samples never reach compositing
      EXPECT_GT(cropped, inside / 10);
      EXPECT_GT(partial, 100);
      EXPECT_GT(cut, 100);
    }
  }
}

}  // namespace
}  // namespace vpsim

