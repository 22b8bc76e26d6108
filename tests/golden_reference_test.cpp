// The golden shear-warp raycaster against the independent image-order
// reference (tests/reference/image_order.h): final images agree at >= 35 dB
// over random views covering every principal axis and both directions,
// shaded and unshaded, MIP / MinIP / LMIP, anisotropic spacing, non-cubic
// volumes, clip planes with falloff. The reference is double precision with
// fine uniform steps, so the residual is the golden's sampling (slice planes,
// base-plane rays, warp). Hard edges (crop cuts, opaque faces seen edge-on)
// are where the two differ most; crop is proven exactly, by sample counts,
// in golden_closed_form_test.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <string>

#include "tests/reference/image_order.h"
#include "tests/test_util.h"

namespace vpsim {
namespace {

constexpr double kMinPsnr = 35;
constexpr int kImage = 96;
// A soft ramp over the whole range with low opacity: Marschner–Lobb's ripple
// (period ~3.4 voxels at n = 41) is near the Nyquist limit, and sharper or
// denser TFs make its shaded texture measure the shear-warp resampling
// (golden -> reference PSNR rises steadily with n at a fixed physical size).
const std::vector<TfPoint> kMlTf = test::ramp_tf(0.05, 1.0, 0.1);

const Volume& cached(const std::string& spec) {
  static std::map<std::string, Volume> cache;
  auto it = cache.find(spec);
  if (it == cache.end()) it = cache.emplace(spec, load_volume(spec)).first;
  return it->second;
}

Vec3d normalized(Vec3d v) {
  const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / l, v[1] / l, v[2] / l};
}

// Views: the first six near +x, -x, +y, -y, +z, -z (tilted up to ~23 degrees),
// then random directions with random up vectors, or azimuth/elevation/roll.
std::vector<Scene::ViewSection> random_views(unsigned seed, int count) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> tilt(-0.3, 0.3), unit(-1, 1), deg(0, 360);
  std::normal_distribution<double> gauss;
  std::vector<Scene::ViewSection> views;
  for (int n = 0; n < count; ++n) {
    Scene::ViewSection v;
    v.width = v.height = kImage;
    if (n % 7 == 5) v.height = 72;  // non-square images too
    v.background = {0.15, 0.1, 0.2};
    v.zoom = n % 5 == 3 ? 1.3 : 1.0;  // some views larger than the image
    if (n < 6) {
      const int axis = n / 2;
      Vec3d d{tilt(rng), tilt(rng), tilt(rng)};
      d[axis] = n % 2 ? -1 : 1;
      v.direction = normalized(d);
      Vec3d up{gauss(rng), gauss(rng), gauss(rng)};
      up[axis] = 0;
      v.up = normalized(up);
    } else if (n % 3 == 0) {
      v.azimuth = deg(rng);
      v.elevation = 80 * unit(rng);
      v.roll = deg(rng);
    } else {
      v.direction = normalized({gauss(rng), gauss(rng), gauss(rng)});
      v.up = normalized({gauss(rng), gauss(rng), gauss(rng)});
    }
    views.push_back(v);
  }
  return views;
}

std::string describe(const Scene::ViewSection& v) {
  char buf[200];
  if (v.direction)
    std::snprintf(buf, sizeof buf, "direction (%.4f %.4f %.4f) up (%.4f %.4f %.4f) zoom %.2f %dx%d", (*v.direction)[0],
                  (*v.direction)[1], (*v.direction)[2], v.up[0], v.up[1], v.up[2], v.zoom, v.width, v.height);
  else
    std::snprintf(buf, sizeof buf, "az %.2f el %.2f roll %.2f zoom %.2f %dx%d", v.azimuth, v.elevation, v.roll, v.zoom,
                  v.width, v.height);
  return buf;
}

// Two lights: a white headlight and a reddish one from the upper right
// (view space), so that the view-to-object mapping of lights matters. Their
// intensities sum to at most 1 per channel, so that ambient + diffuse stays
// within [0, 1], the range PSNR's peak assumes.
std::vector<Light> two_lights() {
  Light head;
  head.direction = {0, 0, 1};
  head.color = {0.55, 0.55, 0.55};
  Light side;
  side.direction = normalized({0.6, 0.7, 0.4});
  side.color = {0.45, 0.3, 0.15};
  return {head, side};
}

Scene make_scene(const Scene::ViewSection& view, std::vector<TfPoint> tf, bool shading) {
  Scene s = default_scene();
  s.view = view;
  s.classification.points = std::move(tf);
  s.classification.opacity_correction = true;
  s.shading.enabled = shading;
  s.shading.lights = two_lights();
  return s;
}

struct Outcome {
  double psnr = 0;
  int principal = -1;
  bool flip = false;
};

// Golden final image vs reference; also checks that the image is not close
// to the bare background (which would make the comparison vacuous).
Outcome compare(const Scene& scene, const Volume& volume, const std::string& name) {
  const test::Rendered g = test::render(scene, volume);
  const ref::Image r = ref::render(scene, volume);
  const auto golden_rgb = test::rgb_of(g.final_image);
  Outcome out;
  out.psnr = test::psnr(golden_rgb, r.rgb);
  out.principal = g.frame.perm[2];
  out.flip = g.frame.flip_k;
  const std::vector<test::Rgb> flat(r.rgb.size(), {scene.view.background[0], scene.view.background[1],
                                                   scene.view.background[2]});
  const double signal = test::psnr(r.rgb, flat);
  EXPECT_LT(signal, 25) << name << ": the reference image is nearly the background; the comparison would be vacuous";
  EXPECT_GE(out.psnr, kMinPsnr) << name << ": " << describe(scene.view) << " S=" << scene.sampling.supersampling
                                << " axis " << out.principal << (out.flip ? " flipped" : "");
  std::printf("  %-28s %-70s S=%d k=%d%c  %6.2f dB (signal %5.1f dB)\n", name.c_str(), describe(scene.view).c_str(),
              scene.sampling.supersampling, out.principal, out.flip ? '-' : '+', out.psnr, signal);
  test::dump_ppm(name + "_golden", scene.view.width, scene.view.height, golden_rgb);
  test::dump_ppm(name + "_reference", scene.view.width, scene.view.height, r.rgb);
  return out;
}

// 20 random views of one data set; asserts that all six (axis, sign) occurred.
void random_view_suite(const std::string& spec_prefix, int n_lo, int n_hi, const std::vector<TfPoint>& tf,
                       unsigned seed, const std::string& name) {
  const auto views = random_views(seed, 20);
  std::set<std::pair<int, bool>> cases;
  for (size_t i = 0; i < views.size(); ++i) {
    const int n = n_lo + int(i) % (n_hi - n_lo + 1);
    const Volume& vol = cached(spec_prefix + std::to_string(n));
    Scene s = make_scene(views[i], tf, /*shading=*/i % 4 != 1);
    s.sampling.supersampling = i % 3 == 2 ? 2 : 1;
    s.sampling.gradient = i % 2 ? GradientEstimator::VoxelInterpolated : GradientEstimator::SampleGrid;
    const Outcome o = compare(s, vol, name + "_" + std::to_string(i) + "_n" + std::to_string(n));
    cases.insert({o.principal, o.flip});
  }
  for (int axis = 0; axis < 3; ++axis)
    for (bool flip : {false, true})
      EXPECT_TRUE(cases.count({axis, flip})) << name << ": no view had principal axis " << axis
                                             << (flip ? " flipped" : " unflipped");
}

// --- geometry: the frame set-up agrees with the scene-level camera ---

TEST(GoldenGeometry, RaysProjectOntoTheirImagePositions) {
  const Volume vol = load_volume("builtin:marschner-lobb?dims=23x17x12&bits=12&spacing=1,0.7,1.6");
  for (const Scene::ViewSection& view : random_views(7, 16)) {
    SCOPED_TRACE(describe(view));
    Scene s = make_scene(view, test::ramp_tf(0.3, 0.7, 0.2), true);
    const FrameSetup f = make_frame(s, vol);
    const ViewBasis basis = view_basis(s.view);
    const int64_t one = arith::kOne;
    auto position = [&](int u, int v, int p) {
      return f.object_position(int64_t(u) * one - f.offset(0, p), int64_t(v) * one - f.offset(1, p), f.pos_k(p));
    };
    // t grows away from the viewer along the principal axis.
    const int k = f.perm[2];
    EXPECT_EQ(f.flip_k, basis.forward[k] < 0);
    double fwd_len = 0;
    for (int a = 0; a < 3; ++a) fwd_len += basis.forward[a] * basis.forward[a];
    for (int u = 0; u < f.base_width; u += 7) {
      for (int v = 0; v < f.base_height; v += 5) {
        const auto expect = f.base_to_image.apply(u, v);
        for (int p : {0, f.planes / 2, f.planes - 1}) {
          const auto got = project_to_image(s.view, vol, basis, position(u, v, p));
          ASSERT_NEAR(got[0], expect[0], 2e-3) << "ray " << u << "," << v << " plane " << p;
          ASSERT_NEAR(got[1], expect[1], 2e-3) << "ray " << u << "," << v << " plane " << p;
        }
        // Consecutive planes are sample_spacing_mm apart, along forward.
        const auto a = position(u, v, 0), b = position(u, v, 1);
        Vec3d step;
        double len = 0, along = 0;
        for (int c = 0; c < 3; ++c) {
          step[c] = (b[c] - a[c]) * vol.spacing[c];
          len += step[c] * step[c];
          along += step[c] * basis.forward[c];
        }
        len = std::sqrt(len);
        ASSERT_NEAR(len, f.sample_spacing_mm, 1e-4 * f.sample_spacing_mm);
        ASSERT_NEAR(along / (len * std::sqrt(fwd_len)), 1.0, 1e-6);
      }
    }
  }
}

// k = the axis with the largest view-direction component measured in voxels.
TEST(GoldenGeometry, PrincipalAxisIsMostParallelToTheView) {
  const Volume vol = load_volume("builtin:marschner-lobb?dims=20x14x9&bits=8&spacing=0.7,1,1.9");
  for (const Scene::ViewSection& view : random_views(11, 30)) {
    Scene s = make_scene(view, test::ramp_tf(0.3, 0.7, 0.2), false);
    const FrameSetup f = make_frame(s, vol);
    const ViewBasis b = view_basis(s.view);
    int best = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(b.forward[a] / vol.spacing[a]) > std::abs(b.forward[best] / vol.spacing[best])) best = a;
    EXPECT_EQ(f.perm[2], best) << describe(view);
  }
}

// --- the reference itself, on closed forms ---

// A constant slab seen along z: every ray inside the silhouette crosses
// (Nz - 1) sz mm, so A = 1 - (1 - a)^(L / Δ0) whatever the step; rays outside
// the projected rectangle have no sample. Also the TF and the gradient.
TEST(Reference, ClosedForms) {
  const Volume vol = load_volume("builtin:constant?dims=12x10x14&bits=8&spacing=1,1.5,0.75");
  const double a = 0.2, length = 13 * 0.75, d0 = 0.75;
  Scene s = make_scene(Scene::ViewSection{}, {{0, 0.5, 0.5, 0.5, a}, {1, 0.5, 0.5, 0.5, a}}, false);
  s.view.direction = Vec3d{0, 0, -1};
  s.view.up = {0, 1, 0};
  s.view.width = 40;
  s.view.height = 33;
  const ViewBasis basis = view_basis(s.view);
  const auto p0 = project_to_image(s.view, vol, basis, {0, 0, 0}), p1 = project_to_image(s.view, vol, basis, {11, 9, 0});
  for (double fraction : {0.25, 0.1}) {
    const ref::Image r = ref::render(s, vol, {fraction});
    int inside = 0;
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x) {
        const bool in = (x - p0[0]) * (x - p1[0]) <= 0 && (y - p0[1]) * (y - p1[1]) <= 0;
        const double A = r.alpha[size_t(y) * size_t(r.width) + size_t(x)];
        ASSERT_NEAR(A, in ? 1 - std::pow(1 - a, length / d0) : 0, 1e-12) << x << "," << y;
        inside += in;
      }
    EXPECT_GT(inside, 100);
  }
  const auto c = ref::transfer({{0.2, 0, 0, 0, 0}, {0.6, 1, 0.5, 0.25, 0.8}}, 0.5);
  EXPECT_NEAR(c[0], 0.75, 1e-15);
  EXPECT_NEAR(c[3], 0.6, 1e-15);
  const Volume ramp = load_volume("builtin:ramp?n=8&bits=8&c0=10&gx=1&gy=2&gz=3&spacing=0.5,1,2");
  const auto g = ref::field_gradient_mm(ramp, {3.3, 4.1, 2.7});
  EXPECT_NEAR(g[0], 2, 1e-12);
  EXPECT_NEAR(g[1], 2, 1e-12);
  EXPECT_NEAR(g[2], 1.5, 1e-12);
  EXPECT_NEAR(ref::field(ramp, {3.3, 4.1, 2.7}), 10 + 3.3 + 8.2 + 8.1, 1e-12);
}

// --- images ---

TEST(GoldenReference, MarschnerLobbRandomViews) {
  random_view_suite("builtin:marschner-lobb?bits=12&n=", 41, 48, kMlTf, 2024, "ml");
}

TEST(GoldenReference, SheppLoganRandomViews) {
  random_view_suite("builtin:shepp-logan?bits=12&n=", 48, 64,
                    test::ramp_tf(0.02, 0.6, 0.2, {0.9, 0.5, 0.4}, {1.0, 1.0, 0.8}), 77, "sl");
}

// A smooth phantom for the MIP family: a bright Gaussian core (0.95) inside
// a dim Gaussian shell (0.5 at radius 12 voxels), off-centre, times a window
// 1 - s^8 per axis (s in [-1, 1]) that vanishes at the faces. The max / min
// of a ray is then a smooth function of the ray (thin shells or near-Nyquist
// ripples would measure sampling, not semantics), and the first local
// maximum (the shell, from any side) differs from the maximum (the core).
// `invert` gives 1 - that, for MinIP.
Volume shell_and_core(bool invert) {
  const std::array<int, 3> dims{48, 46, 44};
  const double c[3] = {24.5, 21.5, 22};
  return test::make_volume(dims, {1, 1, 1}, 12, [&](int x, int y, int z) {
    const int p[3] = {x, y, z};
    double r2 = 0, w = 1;
    for (int a = 0; a < 3; ++a) {
      r2 += (p[a] - c[a]) * (p[a] - c[a]);
      w *= 1 - std::pow(2.0 * p[a] / (dims[a] - 1) - 1, 8);
    }
    const double r = std::sqrt(r2);
    const double v = w * (0.5 * std::exp(-(r - 12) * (r - 12) / 18) + 0.95 * std::exp(-r2 / 32));
    return (invert ? 1 - v : v) * 4095;
  });
}

TEST(GoldenReference, MaximumMinimumAndLocalMaximumIntensity) {
  const Volume bright = shell_and_core(false), dark = shell_and_core(true);
  const auto views = random_views(5, 12);
  for (size_t i = 0; i < views.size(); ++i) {
    Scene s = make_scene(views[i], test::ramp_tf(0.3, 0.7, 0.2), false);
    s.sampling.supersampling = i % 2 ? 2 : 1;
    const int m = int(i % 3);
    s.compositing.mode = m == 0 ? CompositeMode::Mip : m == 1 ? CompositeMode::MinIp : CompositeMode::Lmip;
    s.compositing.lmip_threshold = 0.3;
    // Background = the value at the faces, so the box outline is no edge.
    s.view.background = m == 1 ? Vec3d{1, 1, 1} : Vec3d{0, 0, 0};
    compare(s, m == 1 ? dark : bright, std::string(to_string(s.compositing.mode)) + "_" + std::to_string(i));
    if (s.compositing.mode == CompositeMode::Lmip) {
      // LMIP is not MIP here: the shell comes before the core.
      Scene mip = s;
      mip.compositing.mode = CompositeMode::Mip;
      EXPECT_LT(test::psnr(ref::render(s, bright).rgb, ref::render(mip, bright).rgb), kMinPsnr);
    }
  }
}

TEST(GoldenReference, AnisotropicSpacing) {
  const Volume& vol = cached("builtin:marschner-lobb?bits=12&n=41&spacing=1,1,2");
  const auto views = random_views(31, 8);
  for (size_t i = 0; i < views.size(); ++i) {
    Scene s = make_scene(views[i], kMlTf, i % 2 == 0);
    compare(s, vol, "aniso_" + std::to_string(i) + (i % 2 == 0 ? "_shaded" : ""));
  }
}

TEST(GoldenReference, NonCubicVolume) {
  // Marschner–Lobb stretched over a 47 x 36 x 28 grid, anisotropic too.
  const Volume& a = cached("builtin:marschner-lobb?bits=12&dims=47x36x28");
  const Volume& b = cached("builtin:marschner-lobb?bits=12&dims=47x36x28&spacing=0.8,1.1,1.5");
  const auto views = random_views(43, 8);
  for (size_t i = 0; i < views.size(); ++i) {
    Scene s = make_scene(views[i], kMlTf, i % 2 == 1);
    s.sampling.supersampling = i % 3 == 0 ? 2 : 1;
    compare(s, i < 4 ? a : b, "noncubic_" + std::to_string(i) + (i % 2 == 1 ? "_shaded" : ""));
  }
}

TEST(GoldenReference, ClipPlaneWithFalloff) {
  const auto views = random_views(59, 6);
  for (size_t i = 0; i < views.size(); ++i) {
    // A slab keeps little of the volume: a denser TF there, for signal.
    Scene s = make_scene(views[i], i % 3 == 1 ? test::ramp_tf(0.05, 1.0, 0.2) : kMlTf, i % 2 == 0);
    ClipPlane c;
    c.normal = normalized({0.3, -0.5, 0.8});
    c.distance = -6;
    c.falloff = 4;
    if (i % 3 == 1) c.thickness = 12.0;
    if (i % 3 == 2) c.keep = ClipKeep::Outside;
    s.clip = {c};
    compare(s, cached("builtin:marschner-lobb?bits=12&n=41"), "clip_" + std::to_string(i));
  }
}

// The residual is resolution, not a systematic difference: the same physical
// object (Marschner–Lobb over 47 mm, Δ0 = 1 mm) sampled twice as finely
// brings the golden markedly closer to the reference.
TEST(GoldenReference, ConvergesWithResolution) {
  for (bool shading : {false, true}) {
    Scene s = make_scene(random_views(2024, 8)[7], kMlTf, shading);
    s.classification.reference_spacing = 1;
    double psnr[2];
    for (int fine = 0; fine < 2; ++fine) {
      const Volume& vol = cached(fine ? "builtin:marschner-lobb?bits=12&n=96&spacing=0.5,0.5,0.5"
                                      : "builtin:marschner-lobb?bits=12&n=48");
      psnr[fine] = compare(s, vol, std::string(fine ? "fine" : "coarse") + (shading ? "_shaded" : "")).psnr;
    }
    EXPECT_GT(psnr[1], psnr[0] + 3);
  }
}

// The 35 dB bar is discriminating: errors of the kind a broken golden would
// make (the view 5 degrees off, the side light mirrored left-right, opacity
// correction with 1.3 times the exponent) all fail it on a suite scene that
// passes. (Geometry is held far tighter by GoldenGeometry above.)
TEST(GoldenReference, ThresholdRejectsSmallErrors) {
  const Volume& vol = cached("builtin:marschner-lobb?bits=12&n=41");
  Scene s = make_scene(random_views(3, 7)[6], kMlTf, true);
  s.view.direction.reset();
  s.view.azimuth = 40;
  s.view.elevation = 25;
  const ref::Image r = ref::render(s, vol);
  auto golden_psnr = [&](const Scene& g) { return test::psnr(test::rgb_of(test::render(g, vol).final_image), r.rgb); };
  EXPECT_GE(golden_psnr(s), kMinPsnr);
  Scene view_off = s;
  view_off.view.azimuth += 5;
  EXPECT_LT(golden_psnr(view_off), kMinPsnr);
  Scene light_mirrored = s;
  light_mirrored.shading.lights[1].direction[0] *= -1;
  EXPECT_LT(golden_psnr(light_mirrored), kMinPsnr);
  Scene denser = s;
  denser.classification.reference_spacing = 1 / 1.3;  // exponent 1.3 Δ/Δ0 instead of Δ/Δ0
  EXPECT_LT(golden_psnr(denser), kMinPsnr);
}

}  // namespace
}  // namespace vpsim
