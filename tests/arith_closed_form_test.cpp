// Every operation of the shared arithmetic (arith.h, sample_ops.h, the tables
// of transfer.cpp, the warp) against its closed form in docs/numerics.md,
// evaluated here in double precision from the operation's inputs, never by a
// second call of the function under test. Inputs are chosen so that every term
// of a formula changes the result (off-axis vectors, weights away from 0, ½
// and 1, thresholds on both sides and exactly at the boundary), so that a slip
// in one term (a constant, a swapped weight, a dropped factor, a moved
// boundary) fails a test; each tolerance is stated in float ulps of the
// operands' magnitude.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <random>
#include <vector>

#include "golden/arith/arith.h"
#include "golden/frame/frame.h"
#include "golden/arith/sample_ops.h"
#include "golden/arith/transfer.h"
#include "golden/frame/warp.h"

namespace vpsim {
namespace {

using arith::Rgba;
using arith::Vec3f;
using D4 = std::array<double, 4>;

// One float ulp at 1 (2^-23): tolerances are multiples of it times the
// magnitude of the operands.
constexpr double kUlp = std::numeric_limits<float>::epsilon();

testing::AssertionResult within(double got, double want, double tol) {
  if (std::abs(got - want) <= tol) return testing::AssertionSuccess();
  return testing::AssertionFailure() << std::setprecision(10) << "got " << got << ", want " << want << " (off by "
                                     << got - want << ", tolerance " << tol << ")";
}
void expect_rgba_within(const Rgba& got, const D4& want, double tol) {
  EXPECT_TRUE(within(got.r, want[0], tol)) << "r";
  EXPECT_TRUE(within(got.g, want[1], tol)) << "g";
  EXPECT_TRUE(within(got.b, want[2], tol)) << "b";
  EXPECT_TRUE(within(got.a, want[3], tol)) << "a";
}
D4 to_d(const Rgba& c) { return {c.r, c.g, c.b, c.a}; }

// ------------------------------------------------------------ double vectors

struct V3 {
  double x = 0, y = 0, z = 0;
};
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
V3 normalize(V3 a) { return (1.0 / std::sqrt(dot(a, a))) * a; }
V3 to_d(const Vec3f& v) { return {v.x, v.y, v.z}; }
Vec3f to_f(V3 v) { return {float(v.x), float(v.y), float(v.z)}; }

// ------------------------------------------------------------------ Phong

// docs/numerics.md, Shading: n = -g/|g|; no diffuse or specular where
// g² < 1e-12; over lights with n·L > 0: D += (n·L) c, S += max(0, R·L)^e c,
// R = 2 (n·V) n - V; rgb' = rgb (ka + kd md D) + (ks ms α) S, α unchanged.
D4 phong_ref(const D4& c, const Vec3f& gradient, const std::vector<arith::ShadingLight>& lights,
             const arith::Material& m, const Vec3f& view, double md, double ms) {
  const V3 g = to_d(gradient), v = to_d(view);
  V3 diffuse, specular;
  if (dot(g, g) >= 1e-12) {
    const V3 n = (-1.0 / std::sqrt(dot(g, g))) * g;
    const V3 r = 2.0 * dot(n, v) * n - v;
    for (const auto& light : lights) {
      const V3 l = to_d(light.direction), col = to_d(light.color);
      const double nl = dot(n, l);
      if (nl <= 0) continue;
      diffuse = diffuse + nl * col;
      const double rl = dot(r, l);
      if (rl > 0) specular = specular + std::pow(rl, double(m.exponent)) * col;
    }
  }
  const double ka = m.ambient, kd = double(m.diffuse) * md, ks = double(m.specular) * ms * c[3];
  return {c[0] * (ka + kd * diffuse.x) + ks * specular.x, c[1] * (ka + kd * diffuse.y) + ks * specular.y,
          c[2] * (ka + kd * diffuse.z) + ks * specular.z, c[3]};
}

// Shading: about 25 float roundings of operands <= ~2 lie on the way to a
// channel, and powf turns a relative error δ of R·L into e·δ (e = 5.5 here):
// 16 ulps of 1 (1.9e-6; about 1 ulp is measured). The reflection-vector
// mutation 2 -> 1.9 moves a highlight by percents.
constexpr double kPhongTol = 16 * kUlp;

// Four lights placed relative to the normal and the reflection vector of the
// given gradient and view: two with n·L > 0 and R·L > 0 (different colours),
// one with n·L > 0 but R·L < 0 (diffuse only), one behind the surface with
// R·L > 0 (contributes nothing: specular is gated by n·L too).
struct PhongScene {
  Vec3f gradient, view;
  std::vector<arith::ShadingLight> lights;
  arith::Material material{0.15f, 0.6f, 0.45f, 5.5f};
  Rgba colour{0.21f, 0.34f, 0.13f, 0.57f};  // associated
};
PhongScene phong_scene(const Vec3f& gradient) {
  PhongScene s;
  s.gradient = gradient;
  s.view = to_f(normalize({-0.23, 0.14, 0.96}));
  const V3 g = to_d(gradient), v = to_d(s.view);
  const V3 n = (-1.0 / std::sqrt(dot(g, g))) * g;
  const V3 r = 2.0 * dot(n, v) * n - v;
  const V3 rt = normalize(r - dot(r, n) * n);  // R's tangential direction
  const V3 side = normalize(cross(n, rt));
  auto light = [&](V3 dir, V3 col) { s.lights.push_back({to_f(normalize(dir)), to_f(col)}); };
  light(r + V3{0.12, -0.07, 0.05}, {0.9, 0.75, 0.6});
  light(0.55 * n + 0.8 * side + 0.2 * rt, {0.2, 0.45, 0.8});
  light(0.3 * n - 0.9 * rt, {0.7, 0.3, 0.25});
  light(0.95 * rt - 0.3 * n, {0.5, 0.6, 0.9});
  return s;
}
// The sign pattern phong_scene promises, checked on the float vectors.
void expect_light_cases(const PhongScene& s) {
  const V3 g = to_d(s.gradient), v = to_d(s.view);
  const V3 n = (-1.0 / std::sqrt(dot(g, g))) * g;
  const V3 r = 2.0 * dot(n, v) * n - v;
  auto nl = [&](int l) { return dot(n, to_d(s.lights[size_t(l)].direction)); };
  auto rl = [&](int l) { return dot(r, to_d(s.lights[size_t(l)].direction)); };
  EXPECT_GT(std::abs(n.x), 0.2);  // off axis: every component of n matters
  EXPECT_GT(std::abs(n.y), 0.2);
  EXPECT_GT(nl(0), 0.1);
  EXPECT_GT(rl(0), 0.5);
  EXPECT_GT(nl(1), 0.1);
  EXPECT_GT(rl(1), 0.1);
  EXPECT_GT(nl(2), 0.1);
  EXPECT_LT(rl(2), -0.1);
  EXPECT_LT(nl(3), -0.1);
  EXPECT_GT(rl(3), 0.1);
}

const Vec3f kPhongGradient = to_f(-2.7 * normalize({0.31, -0.42, 0.85}));

TEST(ArithClosedForm, PhongSeveralLightsEveryCase) {
  const PhongScene s = phong_scene(kPhongGradient);
  expect_light_cases(s);
  const D4 c = to_d(s.colour);
  // Every modulation of the diffuse and specular terms.
  for (auto [md, ms] : {std::pair{1.0f, 1.0f}, {0.43f, 1.0f}, {1.0f, 0.61f}, {0.43f, 0.61f}, {0.0f, 0.0f}}) {
    SCOPED_TRACE(testing::Message() << "md " << md << " ms " << ms);
    const arith::GmFactors gm{0.77f, md, ms};  // opacity is applied before shading, not in it
    const Rgba got = arith::shade_phong(s.colour, s.gradient, s.lights.data(), int(s.lights.size()), s.material,
                                        s.view, gm);
    expect_rgba_within(got, phong_ref(c, s.gradient, s.lights, s.material, s.view, md, ms), kPhongTol);
    EXPECT_EQ(got.a, s.colour.a);
  }
  // Each light alone: the diffuse-only light and the light behind the surface.
  for (size_t l = 0; l < s.lights.size(); ++l) {
    SCOPED_TRACE(testing::Message() << "light " << l);
    const std::vector<arith::ShadingLight> one{s.lights[l]};
    const Rgba got = arith::shade_phong(s.colour, s.gradient, one.data(), 1, s.material, s.view, {});
    expect_rgba_within(got, phong_ref(c, s.gradient, one, s.material, s.view, 1, 1), kPhongTol);
  }
  // Behind the surface: exactly the ambient term (one rounding per channel).
  const Rgba behind = arith::shade_phong(s.colour, s.gradient, &s.lights[3], 1, s.material, s.view, {});
  EXPECT_EQ(behind.r, float(c[0] * double(s.material.ambient)));
  EXPECT_EQ(behind.g, float(c[1] * double(s.material.ambient)));
  EXPECT_EQ(behind.b, float(c[2] * double(s.material.ambient)));
}

// The specular gate R·L > 0 where the highlight is faint: at exponent 1 a light
// with R·L = 0.03 adds 0.03·ks·α·c, which a gate moved to R·L > 0.05 would
// drop (at exponent 5.5 such a light adds ~1e-8, below every tolerance: the
// mutation check found the gate untested there). R·L exactly 0 adds nothing.
TEST(ArithClosedForm, PhongSpecularGateAtLowExponent) {
  const PhongScene s = phong_scene(kPhongGradient);
  const V3 g = to_d(s.gradient), v = to_d(s.view);
  const V3 n = (-1.0 / std::sqrt(dot(g, g))) * g;
  const V3 r = 2.0 * dot(n, v) * n - v;
  const V3 side = normalize(cross(n, r));  // perpendicular to R and to n
  arith::Material m = s.material;
  m.exponent = 1.0f;
  for (double rl : {0.03, 0.004}) {
    SCOPED_TRACE(testing::Message() << "R.L " << rl);
    // A unit L with R·L = rl: along R by rl, the rest perpendicular to R.
    const V3 perp = normalize(side + 0.5 * n - dot(side + 0.5 * n, r) * r);
    const V3 l = rl * r + std::sqrt(1 - rl * rl) * perp;
    const std::vector<arith::ShadingLight> one{{to_f(l), {0.8f, 0.55f, 0.35f}}};
    ASSERT_GT(dot(n, to_d(one[0].direction)), 0.1);  // in front of the surface: diffuse and specular
    const double got_rl = dot(to_d(arith::Vec3f{float(r.x), float(r.y), float(r.z)}), to_d(one[0].direction));
    ASSERT_GT(got_rl, 0.5 * rl);
    const Rgba got = arith::shade_phong(s.colour, s.gradient, one.data(), 1, m, s.view, {});
    expect_rgba_within(got, phong_ref(to_d(s.colour), s.gradient, one, m, s.view, 1, 1), kPhongTol);
    // The specular part alone is well above the tolerance.
    EXPECT_GT(double(m.specular) * s.colour.a * rl * 0.35 * 0.5, 50 * kPhongTol);
  }
}

TEST(ArithClosedForm, PhongTinyGradientCutoff) {
  // |unit|² = 0.2304 + 0.36 + 0.4096 = 1 exactly, so g² = t²; t² 0.2 % either
  // side of 1e-12, far beyond the float rounding of g².
  const V3 unit{0.48, -0.6, 0.64};
  const PhongScene s = phong_scene(to_f(-1.0 * unit));
  const D4 c = to_d(s.colour);
  const Vec3f below = to_f(1e-6 * std::sqrt(0.998) * unit), above = to_f(1e-6 * std::sqrt(1.002) * unit);
  ASSERT_LT(dot(to_d(below), to_d(below)), 0.999e-12);
  ASSERT_GT(dot(to_d(above), to_d(above)), 1.001e-12);
  const Rgba lo = arith::shade_phong(s.colour, below, s.lights.data(), int(s.lights.size()), s.material, s.view, {});
  EXPECT_EQ(lo.r, float(c[0] * double(s.material.ambient)));  // ambient only, one rounding
  EXPECT_EQ(lo.g, float(c[1] * double(s.material.ambient)));
  EXPECT_EQ(lo.b, float(c[2] * double(s.material.ambient)));
  EXPECT_EQ(lo.a, s.colour.a);
  // Just above: the full model, with the normal of the tiny gradient.
  const Rgba hi = arith::shade_phong(s.colour, above, s.lights.data(), int(s.lights.size()), s.material, s.view, {});
  const D4 want = phong_ref(c, above, s.lights, s.material, s.view, 1, 1);
  expect_rgba_within(hi, want, kPhongTol);
  EXPECT_GT(want[0], 2 * c[0] * double(s.material.ambient));  // the lit terms are large here
}

// ------------------------------------------------ modulation and shading

// |g| of (1, 1.5, -3) is 3.5 exactly in float: (1 + 2.25) + 9 = 12.25.
const Vec3f kExactMagnitudeGradient{1.0f, 1.5f, -3.0f};

FrameSetup shading_frame(const PhongScene& s) {
  FrameSetup f;
  f.shading = true;
  f.lights = s.lights;
  f.material = s.material;
  f.view_vector = s.view;
  return f;
}

// ops::modulate_and_shade for one factor: opacity scales all four channels
// before shading (so the specular term, α ks ms S, sees the scaled α), and
// the factor is md and/or ms.
D4 modulated_ref(const FrameSetup& f, const Rgba& c, const Vec3f& g, double factor) {
  D4 cd = to_d(c);
  if (f.gm_opacity)
    for (double& x : cd) x *= factor;
  if (!f.shading) return cd;
  return phong_ref(cd, g, f.lights, f.material, f.view_vector, f.gm_diffuse ? factor : 1.0,
                   f.gm_specular ? factor : 1.0);
}

TEST(ArithClosedForm, ModulateAndShadeStepEveryFlag) {
  const PhongScene s = phong_scene(kExactMagnitudeGradient);
  expect_light_cases(s);
  const float mag = 3.5f;
  // Below, exactly at, and above |g|: factor = |g| >= threshold ? 1 : 0.
  for (float threshold : {3.0f, mag, std::nextafter(mag, 0.0f), std::nextafter(mag, 4.0f), 3.75f}) {
    const double factor = double(mag) >= double(threshold) ? 1.0 : 0.0;
    for (int flags = 0; flags < 16; ++flags) {
      FrameSetup f = shading_frame(s);
      f.gm_mode = GmMode::Step;
      f.gm_threshold = threshold;
      f.gm_opacity = flags & 1;
      f.gm_diffuse = flags & 2;
      f.gm_specular = flags & 4;
      f.shading = !(flags & 8);
      SCOPED_TRACE(testing::Message() << "threshold " << threshold << " flags " << flags);
      const Rgba got = ops::modulate_and_shade(f, s.colour, s.gradient);
      expect_rgba_within(got, modulated_ref(f, s.colour, s.gradient, factor), kPhongTol);
    }
  }
  // Modulation off: the plain Phong, whatever the flags and threshold say.
  FrameSetup off = shading_frame(s);
  off.gm_opacity = off.gm_diffuse = off.gm_specular = true;
  off.gm_threshold = 100;
  expect_rgba_within(ops::modulate_and_shade(off, s.colour, s.gradient),
                     phong_ref(to_d(s.colour), s.gradient, s.lights, s.material, s.view, 1, 1), kPhongTol);
}

// A piecewise-linear function through points (x, y) sorted by x, clamped
// outside: the gradient-magnitude transfer function and the TF channels.
double piecewise_linear(const std::vector<std::array<double, 2>>& p, double x) {
  if (x <= p.front()[0]) return p.front()[1];
  for (size_t q = 1; q < p.size(); ++q)
    if (x < p[q][0]) return p[q - 1][1] + (x - p[q - 1][0]) / (p[q][0] - p[q - 1][0]) * (p[q][1] - p[q - 1][1]);
  return p.back()[1];
}

const std::vector<std::array<double, 2>> kGmPoints{{0.5, 0.1}, {2.0, 0.9}, {6.0, 0.35}};

TEST(ArithClosedForm, GradientMagnitudeTable) {
  // 256 entries at |g| = g_max n/255 over [0, g_max], g_max the last point;
  // each rounded once from double: 1 ulp of the entry.
  const auto t = build_gm_table(kGmPoints);
  ASSERT_EQ(t.size(), 256u);
  for (int n = 0; n < 256; ++n) {
    const double want = piecewise_linear(kGmPoints, 6.0 * n / 255.0);
    EXPECT_TRUE(within(t[size_t(n)], want, kUlp * want)) << n;
  }
}

TEST(ArithClosedForm, ModulateAndShadeTable) {
  // The factor is table_lookup of |g| at gm_scale = 255/g_max; away from the
  // table cells that contain a kink of the TF the lookup is the TF itself.
  // Tolerance: entries (1/2 ulp), the index |g|·scale (1/2 ulp of ~140, times
  // the step of ~0.005 between entries) and the lerp: 4 ulps of 1 for the factor,
  // and the Phong tolerance on the shaded sample.
  const auto table = build_gm_table(kGmPoints);
  for (const Vec3f& g : {kExactMagnitudeGradient, Vec3f{0.4f, 0.6f, -1.2f}}) {
    const PhongScene s = phong_scene(g);
    const double mag = std::sqrt(dot(to_d(g), to_d(g)));
    const double factor = piecewise_linear(kGmPoints, mag);
    ASSERT_GT(factor, 0.3);
    ASSERT_LT(factor, 0.8);
    for (int flags = 1; flags < 8; ++flags) {
      FrameSetup f = shading_frame(s);
      f.gm_mode = GmMode::Table;
      f.gm_table = table;
      f.gm_scale = 255.0f / 6.0f;
      f.gm_opacity = flags & 1;
      f.gm_diffuse = flags & 2;
      f.gm_specular = flags & 4;
      SCOPED_TRACE(testing::Message() << "|g| " << mag << " flags " << flags);
      expect_rgba_within(ops::modulate_and_shade(f, s.colour, g), modulated_ref(f, s.colour, g, factor), kPhongTol);
      if (f.gm_opacity) {  // unshaded, the factor itself shows
        f.shading = false;
        expect_rgba_within(ops::modulate_and_shade(f, s.colour, g), modulated_ref(f, s.colour, g, factor), 4 * kUlp);
      }
    }
  }
}

// ------------------------------------------------------------- compositing

const std::vector<Rgba> kSamples{{0.12f, 0.05f, 0.09f, 0.23f},
                                 {0.31f, 0.22f, 0.08f, 0.47f},
                                 {0.04f, 0.17f, 0.26f, 0.35f},
                                 {0.41f, 0.12f, 0.33f, 0.62f},
                                 {0.09f, 0.27f, 0.14f, 0.51f}};

// Samples in ray order (front first), each scaled by its weight:
// C = Σ c_i Π_{j<i} (1 - a_j), A = 1 - Π (1 - a_i).
D4 composite_ref(const std::vector<Rgba>& s, const std::vector<double>& weight = {}) {
  D4 out{};
  double t = 1;
  for (size_t i = 0; i < s.size(); ++i) {
    const double w = weight.empty() ? 1.0 : weight[i];
    out[0] += t * w * s[i].r;
    out[1] += t * w * s[i].g;
    out[2] += t * w * s[i].b;
    t *= 1 - w * s[i].a;
  }
  out[3] = 1 - t;
  return out;
}
// Compositing: per step 2 roundings of values <= 1 carried on: 2 n ulps of 1.
double composite_tol(size_t n) { return 2.0 * double(n) * kUlp; }

TEST(ArithClosedForm, CompositeFrontToBack) {
  Rgba acc;
  for (size_t n = 0; n < kSamples.size(); ++n) {
    arith::composite_front_to_back(acc, kSamples[n]);
    const std::vector<Rgba> front(kSamples.begin(), kSamples.begin() + long(n) + 1);
    SCOPED_TRACE(testing::Message() << n + 1 << " samples");
    expect_rgba_within(acc, composite_ref(front), composite_tol(n + 1));
  }
}

TEST(ArithClosedForm, CompositeBackToFront) {
  Rgba acc;  // planes visited last to first
  for (size_t n = kSamples.size(); n-- > 0;) {
    arith::composite_back_to_front(acc, kSamples[n]);
    const std::vector<Rgba> back(kSamples.begin() + long(n), kSamples.end());
    SCOPED_TRACE(testing::Message() << "from sample " << n);
    expect_rgba_within(acc, composite_ref(back), composite_tol(kSamples.size() - n));
  }
}

TEST(ArithClosedForm, CompositeWithClipWeightAndEarlyTermination) {
  const std::vector<double> weight{1.0, 0.3, 0.75, 0.55, 1.0};
  const std::vector<float> fw(weight.begin(), weight.end());
  FrameSetup f;
  f.mode = CompositeMode::FrontToBack;
  f.early_termination = 0.6f;
  const ops::Blend b = ops::blend_of(f);
  ops::RayState r;
  for (size_t n = 0; n < kSamples.size(); ++n) {
    ops::composite(b, r, kSamples[n], fw[n]);
    const std::vector<Rgba> front(kSamples.begin(), kSamples.begin() + long(n) + 1);
    const D4 want = composite_ref(front, weight);
    SCOPED_TRACE(testing::Message() << n + 1 << " samples");
    expect_rgba_within(r.acc, want, composite_tol(n + 1));
    ASSERT_GT(std::abs(want[3] - 0.6), 1e-3);  // not a rounding question
    EXPECT_EQ(r.done, want[3] >= 0.6);
  }
  // Termination exactly at the accumulated opacity: 0.5 + 0.5·0.5 = 0.75.
  f.early_termination = 0.75f;
  ops::RayState e;
  ops::composite(ops::blend_of(f), e, {0.2f, 0.1f, 0.3f, 0.5f}, 1.0f);
  EXPECT_FALSE(e.done);
  ops::composite(ops::blend_of(f), e, {0.4f, 0.25f, 0.1f, 0.5f}, 1.0f);
  EXPECT_EQ(e.acc.a, 0.75f);
  EXPECT_TRUE(e.done);
  // Off (0): never, even when opaque.
  f.early_termination = 0;
  ops::RayState o;
  ops::composite(ops::blend_of(f), o, {1, 1, 1, 1}, 1.0f);
  EXPECT_EQ(o.acc.a, 1.0f);
  EXPECT_FALSE(o.done);
  // Back to front: the same closed form over the planes visited last to first;
  // no termination in this order.
  f.mode = CompositeMode::BackToFront;
  f.early_termination = 0.1f;
  ops::RayState k;
  for (size_t n = kSamples.size(); n-- > 0;) ops::composite(ops::blend_of(f), k, kSamples[n], fw[n]);
  expect_rgba_within(k.acc, composite_ref(kSamples, weight), composite_tol(kSamples.size()));
  EXPECT_FALSE(k.done);
}

// --------------------------------------------------------- MIP, MinIP, LMIP

// The first local maximum at or above θ: from the first sample >= θ, the
// running maximum of the samples until one is below it; the MIP if no sample
// reaches θ.
double lmip_ref(const std::vector<float>& v, double theta) {
  for (size_t i = 0; i < v.size(); ++i) {
    if (v[i] < theta) continue;
    double m = v[i];
    for (size_t k = i + 1; k < v.size() && v[k] >= m; ++k) m = v[k];
    return m;
  }
  return *std::max_element(v.begin(), v.end());
}

// Feeds the samples as a ray does (stopping when it is done); returns the
// pixel and how many samples it took.
std::pair<Rgba, size_t> run_ray(const FrameSetup& f, const std::vector<float>& v) {
  ops::RayState r;
  size_t n = 0;
  while (n < v.size() && !r.done) ops::accumulate_value(f, r, v[n++]);
  return {ops::finish_ray(f, r), n};
}

TEST(ArithClosedForm, MipMinIpLmip) {
  // A plateau on the way up (1210, 1210) and at a maximum; the minimum in the
  // middle; the global maximum after the first local one.
  const std::vector<float> v{640, 870, 455, 1210, 1210, 1530, 1180, 2040, 990};
  const float to_unit = 1.0f / 4095.0f;
  // The output is m·(1/max) in one float product of floats: exact in double,
  // so the float result is its rounding.
  auto grey = [&](double m) { return float(m * double(to_unit)); };
  FrameSetup f;
  f.value_to_unit = to_unit;
  f.mode = CompositeMode::Mip;
  EXPECT_EQ(run_ray(f, v).first.r, grey(2040));
  f.mode = CompositeMode::MinIp;
  const Rgba mn = run_ray(f, v).first;
  EXPECT_EQ(mn.r, grey(455));
  EXPECT_EQ(mn.g, mn.r);
  EXPECT_EQ(mn.b, mn.r);
  EXPECT_EQ(mn.a, 1.0f);
  f.mode = CompositeMode::Lmip;
  // θ below every sample, exactly at a sample (870: its own local maximum;
  // above it the search starts at the plateau), through the plateau and at
  // the global maximum, and never reached (the MIP).
  for (float theta : {0.0f, 870.0f, 870.5f, 1210.0f, 1530.0f, 1530.5f, 2040.0f, 2500.0f}) {
    SCOPED_TRACE(testing::Message() << "threshold " << theta);
    f.lmip_threshold = theta;
    const auto [px, taken] = run_ray(f, v);
    const double want = lmip_ref(v, theta);
    EXPECT_EQ(px.r, grey(want));
    EXPECT_EQ(px.g, px.r);
    EXPECT_EQ(px.a, 1.0f);
    // The search ends at the first sample below the local maximum.
    size_t first = 0;
    while (first < v.size() && v[first] < theta) ++first;
    size_t end = first < v.size() ? first + 1 : v.size();
    while (end < v.size() && v[end] >= v[end - 1]) ++end;
    EXPECT_EQ(taken, std::min(end + 1, v.size()));
  }
  EXPECT_EQ(lmip_ref(v, 870.0), 870.0);  // the reference itself, by hand
  EXPECT_EQ(lmip_ref(v, 870.5), 1530.0);
  EXPECT_EQ(lmip_ref(v, 2500.0), 2040.0);
  // A plateau followed by a rise is one local maximum: 1400, not 1210.
  f.lmip_threshold = 1000;
  EXPECT_EQ(run_ray(f, {300, 1210, 1210, 1400, 900, 3000}).first.r, grey(1400));
  // An empty ray is transparent black in every MIP-family mode.
  for (CompositeMode m : {CompositeMode::Mip, CompositeMode::MinIp, CompositeMode::Lmip}) {
    f.mode = m;
    const Rgba e = run_ray(f, {}).first;
    EXPECT_EQ(e.r, 0.0f);
    EXPECT_EQ(e.a, 0.0f);
  }
}

// --------------------------------------------------------- classification

TEST(ArithClosedForm, OpacityCorrectionAndAssociatedColour) {
  // α' = 1 - (1 - α)^(Δ/Δ0), stored as (α' r, α' g, α' b, α'), each rounded
  // once from double: 1 ulp of the value.
  const std::vector<std::array<double, 4>> rgba{
      {0.8, 0.35, 0.6, 0.42}, {0.15, 0.9, 0.45, 0.07}, {0.5, 0.55, 0.65, 0.93}, {0.3, 0.2, 0.7, 0.0}, {0.6, 0.1, 0.25, 1.0}};
  for (double spacing : {0.25, 0.6, 1.0, 1.75, 3.2}) {  // Δ/Δ0
    const auto t = build_classification_table(rgba, spacing);
    ASSERT_EQ(t.size(), rgba.size());
    for (size_t n = 0; n < rgba.size(); ++n) {
      SCOPED_TRACE(testing::Message() << "Δ/Δ0 " << spacing << " entry " << n);
      const double a = 1 - std::pow(1 - rgba[n][3], spacing);
      const D4 want{rgba[n][0] * a, rgba[n][1] * a, rgba[n][2] * a, a};
      EXPECT_TRUE(within(t[n].r, want[0], kUlp * want[0]));
      EXPECT_TRUE(within(t[n].g, want[1], kUlp * want[1]));
      EXPECT_TRUE(within(t[n].b, want[2], kUlp * want[2]));
      EXPECT_TRUE(within(t[n].a, want[3], kUlp * want[3]));
    }
  }
}

TEST(ArithClosedForm, TableLookupBetweenEntries) {
  // x = value·scale; lerp(t[⌊x⌋], t[⌊x⌋+1], x - ⌊x⌋). The float index x is
  // rounded (1/2 ulp of x <= 6, times the step between entries <= 0.8), then
  // two roundings of the lerp: 4 ulps of 1.
  const std::vector<float> t{0.05f, 0.62f, 0.18f, 0.93f, 0.41f, 0.77f, 0.26f};
  const float scale = 6.0f / 1000.0f;  // values 0..1000 onto 7 entries
  auto want_at = [&](const auto& table, double value, auto channel) {
    const double x = value * double(scale);
    if (x <= 0) return double(channel(table.front()));
    if (x >= 6) return double(channel(table.back()));
    const size_t i = size_t(x);
    const double a = channel(table[i]), b = channel(table[i + 1]);
    return a + (x - double(i)) * (b - a);
  };
  auto self = [](float y) { return y; };
  for (float value : {37.0f, 213.7f, 388.0f, 500.25f, 611.0f, 979.9f, -4.0f, 1000.0f, 1200.0f}) {
    EXPECT_TRUE(within(arith::table_lookup(t.data(), 7, value, scale), want_at(t, value, self), 4 * kUlp)) << value;
  }
  // The classification table's RGBA lookup, channel by channel.
  std::vector<Rgba> rt;
  for (size_t n = 0; n < t.size(); ++n) rt.push_back({t[n] * 0.5f, t[6 - n] * 0.7f, t[(n + 3) % 7] * 0.3f, t[n]});
  for (float value : {213.7f, 611.0f}) {
    const Rgba got = arith::table_lookup(rt.data(), 7, value, scale);
    EXPECT_TRUE(within(got.r, want_at(rt, value, [](const Rgba& c) { return c.r; }), 4 * kUlp));
    EXPECT_TRUE(within(got.g, want_at(rt, value, [](const Rgba& c) { return c.g; }), 4 * kUlp));
    EXPECT_TRUE(within(got.b, want_at(rt, value, [](const Rgba& c) { return c.b; }), 4 * kUlp));
    EXPECT_TRUE(within(got.a, want_at(rt, value, [](const Rgba& c) { return c.a; }), 4 * kUlp));
  }
}

TEST(ArithClosedForm, PreintegratedLookupBetweenEntries) {
  // Bilinear in the [back][front] table, front along the row; coordinates
  // clamped to [0, size-1]. Tolerance: two rounded coordinates and three
  // lerps of values <= 1: 4 ulps of 1.
  constexpr int n = 5;
  std::vector<Rgba> t(n * n);
  for (int b = 0; b < n; ++b)
    for (int f = 0; f < n; ++f)
      t[size_t(b * n + f)] = {float(0.1 + 0.17 * f + 0.03 * b * b), float(0.9 - 0.11 * b - 0.02 * f * b),
                              float(0.05 * (f + 2 * b)), float(0.2 + 0.13 * f * b / 4.0)};
  const float scale = 4.0f / 1000.0f;
  auto ref = [&](float front, float back) {
    auto coord = [&](float v, int& i, double& w) {
      const double x = std::clamp(double(v) * double(scale), 0.0, double(n - 1));
      i = std::min(int(x), n - 2);
      w = x - i;
    };
    int fi, bi;
    double fw, bw;
    coord(front, fi, fw);
    coord(back, bi, bw);
    D4 out{};
    for (int db = 0; db < 2; ++db)
      for (int df = 0; df < 2; ++df) {
        const D4 c = to_d(t[size_t((bi + db) * n + fi + df)]);
        const double w = (df ? fw : 1 - fw) * (db ? bw : 1 - bw);
        for (size_t ch = 0; ch < 4; ++ch) out[ch] += w * c[ch];
      }
    return out;
  };
  for (auto [front, back] : {std::pair{437.0f, 612.0f}, {612.0f, 437.0f}, {71.3f, 903.9f}, {1000.0f, 333.0f},
                             {-20.0f, 561.0f}, {1500.0f, 1500.0f}}) {
    SCOPED_TRACE(testing::Message() << "front " << front << " back " << back);
    expect_rgba_within(arith::preintegrated_lookup(t.data(), n, front, back, scale), ref(front, back), 4 * kUlp);
  }
}

// ---------------------------------------------------------- preintegration

// A TF with a steep rise of opacity and colour (0.45 -> 0.5) between gentle
// pieces; α stays below 1 so the absorption τ = -ln(1 - α) is smooth enough
// for Simpson's rule.
const std::vector<TfPoint> kPreintTf{{0.0, 0.9, 0.2, 0.1, 0.0},
                                     {0.3, 0.8, 0.6, 0.2, 0.25},
                                     {0.45, 0.2, 0.9, 0.4, 0.35},
                                     {0.5, 0.1, 0.3, 0.95, 0.85},
                                     {1.0, 0.6, 0.4, 0.8, 0.15}};

D4 tf_at(double s) {
  D4 out;
  for (size_t ch = 0; ch < 4; ++ch) {
    std::vector<std::array<double, 2>> p;
    for (const TfPoint& q : kPreintTf) p.push_back({q.value, ch == 0 ? q.r : ch == 1 ? q.g : ch == 2 ? q.b : q.a});
    out[ch] = piecewise_linear(p, s);
  }
  return out;
}

// The emission-absorption integral along a ray segment of length L (in Δ0)
// over which the value goes linearly from sf to sb:
//   A = 1 - exp(-∫0^L τ(s(t)) dt),
//   C = ∫0^L rgb(s(t)) τ(s(t)) exp(-∫0^t τ) dt,
// τ = -ln(1 - α), rgb the TF's non-associated colour. Composite Simpson over
// `steps` intervals for both integrals (the inner one cumulated by Simpson,
// its midpoints by the quadratic through the three nodes).
D4 integrate_segment(double sf, double sb, double len, int steps) {
  const double h = len / steps;
  auto at = [&](double t) {
    const D4 c = tf_at(sf + (sb - sf) * t / len);
    return std::array<double, 4>{c[0], c[1], c[2], -std::log(1 - c[3])};
  };
  double depth = 0;
  D4 out{};
  auto emit = [&](const std::array<double, 4>& c, double d, double w) {
    for (size_t ch = 0; ch < 3; ++ch) out[ch] += w * c[ch] * c[3] * std::exp(-d);
  };
  std::array<double, 4> c0 = at(0);
  for (int k = 0; k < steps; ++k) {
    const auto cm = at((k + 0.5) * h), c1 = at((k + 1) * h);
    const double d_mid = depth + h / 24 * (5 * c0[3] + 8 * cm[3] - c1[3]);
    const double d_end = depth + h / 6 * (c0[3] + 4 * cm[3] + c1[3]);
    emit(c0, depth, h / 6);
    emit(cm, d_mid, 4 * h / 6);
    emit(c1, d_end, h / 6);
    depth = d_end;
    c0 = c1;
  }
  out[3] = -std::expm1(-depth);
  return out;
}

TEST(ArithClosedForm, PreintegratedTableAgainstIntegratedSegment) {
  // Entry [back][front] at values n/(size-1) is the segment from front to
  // back of length Δ/Δ0. The table's opacity is exact up to its float
  // rounding: 2 ulps of 1. Its colour is integrated with one colour per
  // cell of the segment's >= 128 steps, second order in the step
  // (transfer.cpp): up to 7e-6 measured here, tolerance 2e-5. A wrong order,
  // length or absorption is off by 1e-3 or more. (Simpson with 4000 steps
  // agrees with 64000 to 1e-13.)
  constexpr double kAlphaTol = 2 * kUlp, kColourTol = 2e-5;
  constexpr int size = 33;
  const double len = 1.7;
  const auto table = build_preintegration_table(kPreintTf, size, len);
  ASSERT_EQ(table.size(), size_t(size * size));
  for (auto [f, b] : {std::pair{3, 20}, {20, 3}, {14, 16}, {16, 14}, {15, 16}, {0, 32}, {32, 0}, {25, 26}, {10, 10},
                      {15, 15}, {16, 16}}) {
    SCOPED_TRACE(testing::Message() << "front " << f << " back " << b);
    const D4 want = integrate_segment(f / 32.0, b / 32.0, len, 4000);
    const Rgba& got = table[size_t(b * size + f)];
    EXPECT_TRUE(within(got.r, want[0], kColourTol)) << "r";
    EXPECT_TRUE(within(got.g, want[1], kColourTol)) << "g";
    EXPECT_TRUE(within(got.b, want[2], kColourTol)) << "b";
    EXPECT_TRUE(within(got.a, want[3], kAlphaTol)) << "a";
  }
  // front == back: a homogeneous segment, 1 - (1 - α)^L with colour rgb·α'.
  for (int n : {10, 15}) {
    const D4 c = tf_at(n / 32.0);
    const double a = 1 - std::pow(1 - c[3], len);
    expect_rgba_within(table[size_t(n * size + n)], {c[0] * a, c[1] * a, c[2] * a, a}, kUlp);
  }
}

// ------------------------------------------------------- crop and clipping

TEST(ArithClosedForm, CropAllRegions) {
  // Kept iff bit (d_i + 3 d_j + 9 d_k) of the mask; digit 0 below lo, 1 in
  // [lo, hi], 2 above hi. Exact integer tests.
  const unsigned mask = 0x4B3A6D5;  // 27 bits, neither symmetric nor periodic
  const std::array<int64_t, 3> lo{5 * arith::kOne + 1234, 2 * arith::kOne + 77, 7 * arith::kOne + 31000};
  const std::array<int64_t, 3> hi{11 * arith::kOne + 500, 9 * arith::kOne + 20000, 13 * arith::kOne};
  FrameSetup f;
  f.crop = true;
  f.crop_mask = mask;
  f.crop_lo = lo;
  f.crop_hi = hi;
  // Per axis: positions and their digits, boundaries exactly.
  auto positions = [&](int a) {
    return std::vector<std::pair<int64_t, int>>{{lo[a] - 3 * arith::kOne, 0}, {lo[a] - 1, 0}, {lo[a], 1},
                                                {(lo[a] + hi[a]) / 2, 1},     {hi[a], 1},     {hi[a] + 1, 2},
                                                {hi[a] + 2 * arith::kOne, 2}};
  };
  int kept = 0, dropped = 0;
  for (auto [pi, di] : positions(0))
    for (auto [pj, dj] : positions(1))
      for (auto [pk, dk] : positions(2)) {
        ASSERT_EQ(arith::crop_digit(pi, lo[0], hi[0]), di);
        ASSERT_EQ(arith::crop_digit(pj, lo[1], hi[1]), dj);
        ASSERT_EQ(arith::crop_digit(pk, lo[2], hi[2]), dk);
        const bool keep = (mask >> (di + 3 * dj + 9 * dk)) & 1u;
        EXPECT_EQ(arith::crop_keeps(mask, di, dj, dk), keep) << di << dj << dk;
        EXPECT_EQ(ops::visibility(f, pi, pj, pk), keep ? 1.0f : 0.0f) << di << dj << dk;
        (keep ? kept : dropped)++;
      }
  EXPECT_GT(kept, 50);
  EXPECT_GT(dropped, 50);
  f.crop = false;  // crop off keeps everything
  EXPECT_EQ(ops::visibility(f, lo[0] - 1, hi[1] + 1, lo[2] - 1), 1.0f);
}

TEST(ArithClosedForm, ClipDistanceBeyondAndWeight) {
  // d = constant + Σ coeff_a·pos_a, exact: checked in 128-bit integers.
  arith::ClipRegisters c;
  c.coeff[0] = 70123;
  c.coeff[1] = -45678;
  c.coeff[2] = 23456;
  c.constant = -987654321;
  for (auto [pi, pj, pk] : {std::array<int64_t, 3>{3 * arith::kOne + 17, 41 * arith::kOne + 999, 12345},
                            std::array<int64_t, 3>{250 * arith::kOne, 7, 199 * arith::kOne + 65535}}) {
    const __int128 want = __int128(c.constant) + __int128(c.coeff[0]) * pi + __int128(c.coeff[1]) * pj +
                          __int128(c.coeff[2]) * pk;
    EXPECT_TRUE(arith::clip_distance(c, pi, pj, pk) == int64_t(want));
  }
  // beyond, per kind: half-space inside max(0, lo - d), outside max(0, d - lo);
  // slab inside max(0, lo - d, d - hi); slab outside 0 for d <= lo or d >= hi,
  // else min(d - lo, hi - d). Boundaries exactly and one unit either side.
  const int64_t lo = -4'000'000'000, hi = 9'000'000'000, mid = (lo + hi) / 2;
  for (bool slab : {false, true})
    for (bool inside : {true, false}) {
      c.slab = slab;
      c.keep_inside = inside;
      c.lo = lo;
      c.hi = hi;
      for (int64_t d : {lo - 7'000'000'000, lo - 1, lo, lo + 1, mid - 1, mid, mid + 1, hi - 1, hi, hi + 1,
                        hi + 123'456'789'012}) {
        int64_t want;
        if (!slab) want = inside ? std::max<int64_t>(0, lo - d) : std::max<int64_t>(0, d - lo);
        else if (inside) want = std::max({int64_t(0), lo - d, d - hi});
        else want = d <= lo || d >= hi ? 0 : std::min(d - lo, hi - d);
        EXPECT_EQ(arith::clip_beyond(c, d), want) << "slab " << slab << " inside " << inside << " d " << d;
      }
    }
  // weight = 1 - beyond/falloff, clamped to [0, 1]: two rounded conversions,
  // a division and a subtraction, 2 ulps of 1. A falloff beyond 2^32.
  const int64_t falloff = 10'000'000'000;
  for (double fraction : {0.3, 0.55, 0.001, 0.999}) {
    const int64_t beyond = int64_t(fraction * double(falloff));
    EXPECT_TRUE(within(arith::clip_weight(beyond, falloff), 1 - double(beyond) / double(falloff), 2 * kUlp))
        << fraction;
  }
  EXPECT_EQ(arith::clip_weight(0, falloff), 1.0f);
  EXPECT_EQ(arith::clip_weight(falloff, falloff), 0.0f);
  EXPECT_EQ(arith::clip_weight(falloff + 1, falloff), 0.0f);
  EXPECT_EQ(arith::clip_weight(3, 10), 1.0f - 3.0f / 10.0f);
  EXPECT_TRUE(within(arith::clip_weight(3, 10), 0.7, kUlp));
  EXPECT_EQ(arith::clip_weight(1, 0), 0.0f);  // hard edge
  EXPECT_EQ(arith::clip_weight(0, 0), 1.0f);
}

TEST(ArithClosedForm, VisibilityMultipliesClipWeights) {
  // Three planes, each leaving a fractional weight at the position, then a
  // hard-edged one; crop drops regardless. Three weights (2 ulps each, of
  // factors < 1) and two products: 4 ulps of 1.
  const int64_t pi = 20 * arith::kOne + 1000, pj = 7 * arith::kOne + 300, pk = 33 * arith::kOne + 4242;
  FrameSetup f;
  auto plane = [&](std::array<int64_t, 3> coeff, bool slab, bool inside, int64_t lo, int64_t hi, int64_t falloff) {
    arith::ClipRegisters c;
    for (int a = 0; a < 3; ++a) c.coeff[a] = coeff[size_t(a)];
    c.constant = 12345;
    c.slab = slab;
    c.keep_inside = inside;
    c.lo = lo;
    c.hi = hi;
    c.falloff = falloff;
    return c;
  };
  auto distance = [&](const arith::ClipRegisters& c) {
    return c.constant + c.coeff[0] * pi + c.coeff[1] * pj + c.coeff[2] * pk;
  };
  // Each plane's kept edge placed at a chosen distance from the point.
  arith::ClipRegisters a = plane({40000, -25000, 9000}, false, true, 0, 0, 3'000'000'000);
  a.lo = distance(a) + 900'000'000;  // beyond 0.3 of the falloff
  arith::ClipRegisters b = plane({-11000, 65536, 30000}, true, true, 0, 0, 2'000'000'000);
  b.lo = distance(b) - 5'000'000'000;
  b.hi = distance(b) - 1'100'000'000;  // beyond 0.55
  arith::ClipRegisters c = plane({5000, 7000, -60000}, true, false, 0, 0, 4'000'000'000);
  c.lo = distance(c) - 3'000'000'000;
  c.hi = distance(c) + 800'000'000;  // nearer edge 0.8e9: beyond 0.2
  f.clips = {a, b, c};
  const double want = (1 - 0.3) * (1 - 0.55) * (1 - 0.2);
  EXPECT_TRUE(within(ops::visibility(f, pi, pj, pk), want, 4 * kUlp));
  // Crop keeping the point's region leaves the product; dropping it, 0.
  f.crop = true;
  f.crop_lo = {0, 0, 0};
  f.crop_hi = {100 * arith::kOne, 100 * arith::kOne, 100 * arith::kOne};
  f.crop_mask = 1u << (1 + 3 + 9);
  EXPECT_TRUE(within(ops::visibility(f, pi, pj, pk), want, 4 * kUlp));
  f.crop_mask = 0x7ffffff & ~(1u << (1 + 3 + 9));
  EXPECT_EQ(ops::visibility(f, pi, pj, pk), 0.0f);
  // A hard-edged plane the point lies beyond by one unit: 0.
  f.crop = false;
  arith::ClipRegisters hard = plane({1, 2, 3}, false, true, 0, 0, 0);
  hard.lo = distance(hard) + 1;
  f.clips.push_back(hard);
  EXPECT_EQ(ops::visibility(f, pi, pj, pk), 0.0f);
  f.clips.back().lo = distance(hard);  // exactly on its edge: kept
  EXPECT_TRUE(within(ops::visibility(f, pi, pj, pk), want, 4 * kUlp));
}

// ------------------------------------------------------------------- warp

TEST(ArithClosedForm, WarpBilinearOverBackground) {
  // Each final pixel centre (x, y) maps to (u, v) = M⁻¹(x, y); the base plane
  // is bilinear there with texels at integers and transparent outside; then
  // rgb + (1 - a)·background, α = 1. Tolerance: float weights (1/2 ulp), three
  // lerps and the blend of values <= 1: 4 ulps of 1.
  constexpr int w = 9, h = 7;
  Image base(w, h);
  std::mt19937 rng(22);
  std::uniform_real_distribution<float> u01(0, 1);
  for (Rgba& p : base.pixels) {
    p.a = 0.2f + 0.75f * u01(rng);
    p.r = p.a * u01(rng);
    p.g = p.a * u01(rng);
    p.b = p.a * u01(rng);
  }
  FrameSetup f;
  f.base_to_image.m = {1.21, -0.47, 3.27, 0.39, 0.93, 1.61};  // rotation, anisotropic scale, shear
  f.image_width = 16;
  f.image_height = 14;
  f.background = {0.23f, 0.41f, 0.67f};
  const Image out = warp_to_image(base, f);
  ASSERT_EQ(out.width, 16);
  ASSERT_EQ(out.height, 14);
  const auto& m = f.base_to_image.m;
  const double det = m[0] * m[4] - m[1] * m[3];
  auto texel = [&](int x, int y) { return x >= 0 && x < w && y >= 0 && y < h ? to_d(base.at(x, y)) : D4{}; };
  int interior = 0, edge = 0, outside = 0;
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      const double u = (m[4] * (x - m[2]) - m[1] * (y - m[5])) / det;
      const double v = (-m[3] * (x - m[2]) + m[0] * (y - m[5])) / det;
      const double fu = std::floor(u), fv = std::floor(v), wu = u - fu, wv = v - fv;
      const int iu = int(fu), iv = int(fv);
      D4 c{};
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const D4 t = texel(iu + dx, iv + dy);
          const double wt = (dx ? wu : 1 - wu) * (dy ? wv : 1 - wv);
          for (size_t ch = 0; ch < 4; ++ch) c[ch] += wt * t[ch];
        }
      if (u <= -1 || u >= w || v <= -1 || v >= h) ++outside;
      else if (iu >= 0 && iv >= 0 && iu + 1 < w && iv + 1 < h) ++interior;
      else ++edge;
      const D4 want{c[0] + (1 - c[3]) * f.background[0], c[1] + (1 - c[3]) * f.background[1],
                    c[2] + (1 - c[3]) * f.background[2], 1.0};
      SCOPED_TRACE(testing::Message() << "pixel " << x << "," << y << " at " << u << "," << v);
      expect_rgba_within(out.at(x, y), want, 4 * kUlp);
    }
  EXPECT_GT(interior, 20);
  EXPECT_GT(edge, 10);
  EXPECT_GT(outside, 10);
}

// ------------------------------------------------------ interpolation, gradient

TEST(ArithClosedForm, WeightOfAndLerp) {
  for (int64_t frac : {int64_t(1), int64_t(20493), int64_t(47111), arith::kOne - 1})
    EXPECT_EQ(double(arith::weight_of(frac)), double(frac) / 65536.0);  // exact
  // a + w (b - a): two roundings, 1 ulp of max(|a|, |b|).
  for (auto [a, b, w] : {std::array<float, 3>{1234.5f, 3071.25f, 0.3127f}, {0.83f, -0.41f, 0.7188f},
                         {-17.0f, 2.5f, 0.0913f}}) {
    EXPECT_TRUE(within(arith::lerp(a, b, w), a + double(w) * (double(b) - a), kUlp * std::max(std::abs(a), std::abs(b))));
  }
}

TEST(ArithClosedForm, TrilinearAtNonTrivialWeights) {
  // Σ v_ijk · (wi or 1-wi)(wj or 1-wj)(wk or 1-wk) over the 8 corners:
  // bilinear along i then j, between_slices along k. Three levels of lerp,
  // each 2 roundings of values <= max|v|: 4 ulps of max|v|.
  const float v[2][2][2] = {{{1234, 3071}, {87, 2500}}, {{4001, 17}, {999, 3333}}};  // [k][j][i]
  const float wi = arith::weight_of(20493), wj = arith::weight_of(47111), wk = arith::weight_of(9001);
  double want = 0;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i)
        want += v[k][j][i] * (i ? wi : 1 - double(wi)) * (j ? wj : 1 - double(wj)) * (k ? wk : 1 - double(wk));
  const float b0 = arith::bilinear(v[0][0][0], v[0][0][1], v[0][1][0], v[0][1][1], wi, wj);
  const float b1 = arith::bilinear(v[1][0][0], v[1][0][1], v[1][1][0], v[1][1][1], wi, wj);
  EXPECT_TRUE(within(arith::between_slices(b0, b1, wk), want, 4 * kUlp * 4001));
  // The same for RGBA corners, and the lanes of the pipelines.
  const Rgba c[2][2][2] = {{{{0.1f, 0.7f, 0.3f, 0.9f}, {0.6f, 0.2f, 0.8f, 0.4f}}, {{0.35f, 0.15f, 0.95f, 0.5f}, {0.05f, 0.85f, 0.45f, 0.65f}}},
                           {{{0.75f, 0.4f, 0.1f, 0.2f}, {0.25f, 0.55f, 0.6f, 1.0f}}, {{0.9f, 0.05f, 0.7f, 0.3f}, {0.45f, 0.3f, 0.2f, 0.8f}}}};
  D4 wc{};
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        const double wt = (i ? wi : 1 - double(wi)) * (j ? wj : 1 - double(wj)) * (k ? wk : 1 - double(wk));
        const D4 x = to_d(c[k][j][i]);
        for (size_t ch = 0; ch < 4; ++ch) wc[ch] += wt * x[ch];
      }
  const Rgba r0 = arith::bilinear(c[0][0][0], c[0][0][1], c[0][1][0], c[0][1][1], wi, wj);
  const Rgba r1 = arith::bilinear(c[1][0][0], c[1][0][1], c[1][1][0], c[1][1][1], wi, wj);
  expect_rgba_within(arith::between_slices(r0, r1, wk), wc, 4 * kUlp);
  const std::array<float, 4> l0{r0.r, r0.g, r0.b, r0.a}, l1{r1.r, r1.g, r1.b, r1.a};
  const auto lanes = arith::between_slices(l0, l1, wk);
  for (size_t q = 0; q < 4; ++q) EXPECT_TRUE(within(lanes[q], wc[q], 4 * kUlp)) << q;
  // The smallest non-zero weight still reads the next slice.
  const float tiny = arith::weight_of(1);
  EXPECT_TRUE(within(arith::between_slices(b0, b1, tiny), b0 + double(tiny) * (double(b1) - b0), kUlp * 4001));
  EXPECT_NE(arith::between_slices(b0, b1, tiny), b0);
}

TEST(ArithClosedForm, GradientOperations) {
  // (p - m)/2: one rounding; per-axis products: one rounding each;
  // sqrt((x² + y²) + z²): four roundings under a square root, 2 ulps; all
  // relative to the result.
  const float m = 1234.5678f, p = 3071.2345f;
  const double cd = (double(p) - m) / 2;
  EXPECT_TRUE(within(arith::central_difference(m, p), cd, kUlp * cd));
  const Vec3f inv{float(1 / 0.7), float(1 / 1.3), float(1 / 2.1)};
  const Vec3f g = arith::physical_gradient(918.3f, -231.7f, 57.9f, inv);
  EXPECT_TRUE(within(g.x, 918.3f * double(inv.x), kUlp * 918.3 / 0.7));
  EXPECT_TRUE(within(g.y, -231.7f * double(inv.y), kUlp * 231.7 / 1.3));
  EXPECT_TRUE(within(g.z, 57.9f * double(inv.z), kUlp * 57.9 / 2.1));
  const double mag = std::sqrt(double(g.x) * g.x + double(g.y) * g.y + double(g.z) * g.z);
  EXPECT_TRUE(within(arith::gradient_magnitude(g), mag, 2 * kUlp * mag));
  const Vec3f q{0.3f, -0.4f, -1.2f};
  const double qm = std::sqrt(double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z);
  EXPECT_TRUE(within(arith::gradient_magnitude(q), qm, 2 * kUlp * qm));
}

}  // namespace
}  // namespace vpsim
