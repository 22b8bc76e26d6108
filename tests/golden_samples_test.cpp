// The golden's samples against the image-order reference at the same
// positions: for rays through chosen base-plane pixels, every sample the
// golden computes (SampleProber::trace_ray, the per-sample step of
// render_golden itself) is compared with the reference's own arithmetic in
// double (tests/reference/image_order.h) evaluated at exactly the sample's
// object-space position. Two chains per sample:
//   stage by stage: each reference step fed the golden's inputs to that step
//     (value and gradient at the position; classification of the golden's
//     value; Phong of the golden's colour and gradient; the ray's state as
//     the double-precision recurrence over the golden's weighted samples),
//     within a few float roundings (the bound of each step is derived below);
//   end to end: the reference alone (its value, gradient, classification,
//     visibility, Phong and recurrence), within the stage bounds plus the
//     reference's sensitivity to its inputs times the golden's measured
//     input differences (each checked against its own bound).
// The gradient is compared at every sample, edges included: the golden's
// edge-replicated volume and the reference's clamped addressing are the
// same field, and both gradients are its central difference with h = 1.
// Every traced ray's last state also gives render_golden's pixel, bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <string>

#include "golden/arith/sample_ops.h"
#include "tests/reference/image_order.h"
#include "tests/test_util.h"

namespace vpsim {
namespace {

using R4 = ref::Rgba;
using V3 = std::array<double, 3>;

constexpr double kU = 0x1p-24;  // unit roundoff of binary32
constexpr int kTableSize = 4096;

double dot3(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
R4 of(const arith::Rgba& c) { return {c.r, c.g, c.b, c.a}; }
R4 scaled(R4 c, double w) {
  for (double& x : c) x *= w;
  return c;
}
double max_abs(const R4& a, const R4& b) {
  double m = 0;
  for (int k = 0; k < 4; ++k) m = std::max(m, std::abs(a[k] - b[k]));
  return m;
}
double max_abs3(const V3& a, const V3& b) {
  return std::max({std::abs(a[0] - b[0]), std::abs(a[1] - b[1]), std::abs(a[2] - b[2])});
}

// TF control points on table entries (n / (T - 1)): the TF is then linear
// within every table cell, and the table's lerp differs from the TF only by
// the curvature of opacity correction and of the associated product.
std::vector<TfPoint> node_tf() {
  auto at = [](int n) { return double(n) / (kTableSize - 1); };
  return {{0, 0.9, 0.5, 0.2, 0},
          {at(700), 0.9, 0.5, 0.2, 0},
          {at(1900), 0.3, 0.8, 0.4, 0.35},
          {at(2900), 0.95, 0.9, 0.7, 0.15},
          {at(3600), 0.6, 0.7, 1.0, 0.55},
          {1, 0.6, 0.7, 1.0, 0.55}};
}

// Three coloured lights off every axis of the view (view space).
std::vector<Light> three_lights() {
  Light a, b, c;
  a.direction = test::normalized({0.2, 0.1, 1});
  a.color = {0.4, 0.4, 0.4};
  b.direction = test::normalized({0.6, 0.7, 0.4});
  b.color = {0.45, 0.3, 0.15};
  c.direction = test::normalized({-0.7, -0.3, 0.6});
  c.color = {0.1, 0.25, 0.4};
  return {a, b, c};
}

Scene shaded_scene(const Vec3d& direction, const Vec3d& up) {
  Scene s = default_scene();
  s.view.direction = test::normalized(direction);
  s.view.up = up;
  s.view.width = s.view.height = 64;
  s.classification.points = node_tf();
  s.classification.table_size = kTableSize;
  s.classification.opacity_correction = true;
  s.classification.reference_spacing = 0.8;  // Δ/Δ0 away from 1
  s.shading.enabled = true;
  s.shading.lights = three_lights();
  s.shading.ambient = 0.25;
  s.shading.diffuse = 0.6;
  s.shading.specular = 0.45;
  s.shading.exponent = 12.5;
  return s;
}

// The worst error of each quantity, as a fraction of its tolerance.
struct Report {
  std::map<std::string, std::pair<double, double>> worst;  // name -> (max |error|, max |error| / tolerance)
  std::map<std::string, std::pair<double, double>> tolerance;  // name -> (min, max) tolerance
  std::map<std::string, long> count;
  int failures = 0;
  void check(const std::string& what, double error, double tolerance, const std::string& where) {
    auto& w = worst[what];
    w.first = std::max(w.first, error);
    w.second = std::max(w.second, tolerance > 0 ? error / tolerance : (error > 0 ? 1e300 : 0));
    auto [it, fresh] = this->tolerance.try_emplace(what, tolerance, tolerance);
    if (!fresh) it->second = {std::min(it->second.first, tolerance), std::max(it->second.second, tolerance)};
    ++count[what];
    if (!(error <= tolerance) && ++failures <= 12)
      ADD_FAILURE() << what << ": |error| " << error << " > tolerance " << tolerance << " at " << where;
  }
  void print(const std::string& name) const {
    std::printf("  %s\n", name.c_str());
    for (const auto& [what, w] : worst)
      std::printf("    %-24s n=%5ld  max |err| %.2e  max |err|/tol %.3f  tol %.2e..%.2e\n", what.c_str(),
                  count.at(what), w.first, w.second, tolerance.at(what).first, tolerance.at(what).second);
  }
};

// Everything of one frame the comparisons need.
struct Setup {
  const Scene& scene;
  const Volume& vol;
  FrameSetup f;
  Image base;
  double M = 0;          // max voxel value
  double exponent = 1;   // Δ / Δ0 of opacity correction
  std::vector<TfPoint> tf;
  ref::Lighting lighting;
  // Classification bounds over the TF (normalised value x): Lipschitz
  // constant and the largest deviation of the TF from its chord over a
  // table cell.
  double tf_slope = 0, tf_chord = 0;
  double light_sum = 0;  // Σ over lights of the largest colour channel
  std::vector<V3> light_dirs;

  Setup(const Scene& s, const Volume& v)
      : scene(s), vol(v), f(make_frame(s, v)), base(render_golden(f, v, 1).base_plane), M(v.max_value()),
        tf(s.classification.points), lighting(s) {
    // Δ from two consecutive planes of one ray, in mm; Δ0 as the scene gives it.
    const V3 a = test::sample_position(f, 0, 0, 0), b = test::sample_position(f, 0, 0, 1);
    double d2 = 0;
    for (int c = 0; c < 3; ++c) d2 += std::pow((b[c] - a[c]) * v.spacing[c], 2);
    const double min_spacing = std::min({v.spacing[0], v.spacing[1], v.spacing[2]});
    const double d0 = s.classification.reference_spacing > 0 ? s.classification.reference_spacing : min_spacing;
    exponent = s.classification.opacity_correction ? std::sqrt(d2) / d0 : 1.0;
    // The classified TF on a grid of 8 points per table cell.
    const int T = s.classification.table_size, sub = 8;
    const double h = 1.0 / (T - 1);
    R4 prev = ref::classify(tf, 0, exponent);
    for (int n = 0; n + 1 < T; ++n) {
      const R4 lo = ref::classify(tf, n * h, exponent), hi = ref::classify(tf, (n + 1) * h, exponent);
      for (int q = 1; q <= sub; ++q) {
        const double w = double(q) / sub;
        const R4 c = ref::classify(tf, (n + w) * h, exponent);
        tf_slope = std::max(tf_slope, max_abs(c, prev) / (h / sub));
        R4 chord;
        for (int k = 0; k < 4; ++k) chord[k] = lo[k] + w * (hi[k] - lo[k]);
        tf_chord = std::max(tf_chord, max_abs(c, chord));
        prev = c;
      }
    }
    for (const Light& l : s.shading.lights) light_sum += std::max({l.color[0], l.color[1], l.color[2]});
    light_dirs = lighting.light_directions();
  }

  // --- tolerances, in the order of the step ---
  // Value: three nested lerp levels (i, j, then between slices), each at
  // most three roundings of a magnitude <= M; the weights are convex, so
  // errors of inner levels do not grow.
  double tol_value() const { return 8 * kU * M; }
  // Gradient per component: a central difference of two values (each within
  // tol_value) plus the rounding of the difference, or an interpolation of
  // exact voxel differences; times 1/spacing, itself rounded to float.
  double tol_gradient() const {
    const double s = std::min({vol.spacing[0], vol.spacing[1], vol.spacing[2]});
    return 20 * kU * M / s;
  }
  // Classification of a given value: entries rounded to float (u), the lerp
  // (two roundings per level, values <= 1), the index x = value·scale with
  // the scale rounded (|Δx| <= 2u x, i.e. 2u of the normalised value, times
  // the TF's slope), and the TF's curvature within a cell (the chord bound,
  // measured on a grid 8 times finer than the table, with 25 % margin).
  double tol_classify() const { return 6 * kU + 2 * kU * tf_slope + 1.25 * tf_chord; }
  // Clip weight: the driver rounds each plane coefficient (mm per voxel) to
  // 2^-16, i.e. by <= 2^-17 mm per voxel of distance from the volume's centre
  // along that axis, and its distance and falloff registers to 2^-32 mm; the
  // weight moves by that over the falloff, plus the rounding of the float
  // division. Without clip planes (or crop) the weight is exactly 1.
  double tol_visibility(const V3& p) const {
    double tol = 0;
    for (const ClipPlane& c : scene.clip) {
      double d = 0;
      for (int a = 0; a < 3; ++a) d += std::abs(p[a] - (vol.dims[a] - 1) / 2.0);
      tol += (0x1p-17 * d + 0x1p-31) / c.falloff + 2 * kU;
    }
    return tol;
  }
  // Phong of a given colour and gradient: n is normalised in float (~4u per
  // component), n·L, n·V and R·L are dot products of unit vectors with
  // float-rounded lights and view (<= 8u, 8u, 24u absolute); the specular
  // term moves by e·(R·L)^(e-1)·24u <= 24 e u per light, the diffuse one by
  // 8u per light, each times its colour and coefficient; then a few
  // roundings of the result.
  double tol_shade(const R4& c) const {
    const auto& sh = scene.shading;
    const double rgb = std::max({c[0], c[1], c[2]});
    return kU * (8 + light_sum * (8 * sh.diffuse * rgb + 24 * sh.exponent * sh.specular * c[3]) + 4 * (1 + light_sum));
  }
  // Phong's sensitivity to the normal: |dn| = 2 |dg| / |g| moves each
  // diffuse term by <= |dn| and each R·L by <= 4 |dn|.
  double shade_per_normal(const R4& c) const {
    const auto& sh = scene.shading;
    const double rgb = std::max({c[0], c[1], c[2]});
    return light_sum * (sh.diffuse * rgb + 4 * sh.exponent * sh.specular * c[3]);
  }
  // Phong's output per unit of input colour error.
  double shade_per_colour() const {
    const auto& sh = scene.shading;
    return sh.ambient + sh.diffuse * light_sum + sh.specular * light_sum;
  }
};

// Whether the normal of gradient g (object axes) has n·L within `margin` of
// 0 for some light: there Phong's specular term switches on or off, a
// discontinuity that no tolerance covers.
bool near_terminator(const Setup& s, const V3& g, double margin) {
  const double g2 = dot3(g, g);
  if (g2 < 1e-12) return false;
  const double inv = 1 / std::sqrt(g2);
  const V3 n{-g[0] * inv, -g[1] * inv, -g[2] * inv};
  for (const V3& l : s.light_dirs)
    if (std::abs(dot3(n, l)) < margin) return true;
  return false;
}

struct RayTotals {
  int samples = 0, composited = 0, near_terminator = 0, done = 0;
};

RayTotals check_ray(const Setup& s, const SampleProber& prober, int u, int v, Report& rep) {
  const FrameSetup& f = s.f;
  const std::vector<SampleTrace> trace = prober.trace_ray(u, v);
  RayTotals totals;
  char where_ray[64];
  std::snprintf(where_ray, sizeof where_ray, "ray (%d, %d)", u, v);

  // Bit for bit: the traced ray's pixel is render_golden's.
  const arith::Rgba pixel = trace.empty() ? arith::Rgba{} : ops::finish_ray(f, trace.back().after);
  const arith::Rgba golden = s.base.at(u, v);
  EXPECT_EQ(std::memcmp(&pixel, &golden, sizeof pixel), 0)
      << where_ray << ": trace " << pixel.r << " " << pixel.g << " " << pixel.b << " " << pixel.a << ", render "
      << golden.r << " " << golden.g << " " << golden.b << " " << golden.a;

  const bool alpha = ops::alpha_mode(f.mode);
  const bool btf = f.mode == CompositeMode::BackToFront;
  const bool shading = s.scene.shading.enabled;
  R4 acc_stage{0, 0, 0, 0}, acc_ref{0, 0, 0, 0};
  // Propagated bounds of the end-to-end recurrence: of every channel (back to
  // front), or of the opacity and of the colour (front to back).
  double tol_acc_ref = 0, tol_acc_ref_colour = 0;
  int steps = 0;
  bool any = false;
  double extreme = 0, extreme_ref = 0;
  int last_plane = -1;
  arith::Rgba last_acc;
  for (const SampleTrace& t : trace) {
    const std::string where = std::string(where_ray) + " plane " + std::to_string(t.plane);
    // Consecutive planes in compositing order, each position inside the volume.
    if (last_plane >= 0) {
      EXPECT_EQ(t.plane, last_plane + (btf ? -1 : 1)) << where;
    }
    last_plane = t.plane;
    EXPECT_TRUE(test::in_volume(s.vol, t.object)) << where;
    EXPECT_EQ(t.object, test::sample_position(f, u, v, t.plane)) << where;
    if (t.fate == SampleFate::RayDone) {  // the ray's state stays as it was
      ++totals.done;
      EXPECT_EQ(std::memcmp(&t.after.acc, &last_acc, sizeof last_acc), 0) << where;
      continue;
    }
    last_acc = t.after.acc;
    ++totals.samples;

    const double value_ref = ref::field(s.vol, t.object);
    rep.check("value", std::abs(t.value - value_ref), s.tol_value(), where);
    const V3 grad_ref = ref::field_gradient_mm(s.vol, t.object);
    rep.check("gradient", max_abs3(t.gradient_object, grad_ref), s.tol_gradient(), where);
    const double w_ref = ref::visibility(s.scene, s.vol, t.object);
    const double tol_w = s.tol_visibility(t.object);
    rep.check("visibility", std::abs(t.visibility - w_ref), tol_w, where);
    if (t.fate == SampleFate::Invisible) {
      EXPECT_LE(w_ref, tol_w) << where;
      continue;
    }

    if (!alpha) {  // MIP / MinIP: the running extreme of the values
      const bool mip = f.mode == CompositeMode::Mip;
      auto pick = [&](double e, double x) { return !any ? x : mip ? std::max(e, x) : std::min(e, x); };
      extreme = pick(extreme, t.value);
      extreme_ref = pick(extreme_ref, value_ref);
      any = true;
      // Of the golden's own values exactly; of the reference's within tol_value.
      rep.check("extreme (stage)", std::abs(t.after.extreme - extreme), 0, where);
      rep.check("extreme (end to end)", std::abs(t.after.extreme - extreme_ref), s.tol_value(), where);
      continue;
    }

    // Classification: of the golden's value, and of the reference's own
    // (the stage bound plus the TF's slope times the values' difference,
    // itself within tol_value).
    const R4 cls = of(t.classified);
    const R4 cls_stage = ref::classify(s.tf, t.value / s.M, s.exponent);
    const R4 cls_ref = ref::classify(s.tf, value_ref / s.M, s.exponent);
    rep.check("classified (stage)", max_abs(cls, cls_stage), s.tol_classify(), where);
    const double tol_cls_ref = s.tol_classify() + s.tf_slope * std::abs(t.value - value_ref) / s.M;
    rep.check("classified (end to end)", max_abs(cls, cls_ref), tol_cls_ref, where);

    // The reference's own sample, end to end. Its bound: the stage bound
    // plus the reference's sensitivity to its inputs times the golden's
    // measured input differences (each checked above against its bound):
    // Phong gains <= shade_per_colour() per unit of colour and
    // shade_per_normal() per unit of normal, |dn| <= 2 |dg| / |g|.
    R4 shaded_ref = cls_ref;
    double tol_sample_ref = tol_cls_ref;
    if (shading) {
      shaded_ref = s.lighting.shade(cls_ref, grad_ref);
      const double g = std::sqrt(dot3(grad_ref, grad_ref));
      const double dg = std::sqrt(3.0) * max_abs3(t.gradient_object, grad_ref);
      const double dn = dg == 0 ? 0.0 : g > 0 ? std::min(2.0, 2 * dg / g) : 2.0;
      tol_sample_ref = s.tol_shade(cls_ref) + s.shade_per_colour() * tol_cls_ref + s.shade_per_normal(cls_ref) * dn;
      if (near_terminator(s, grad_ref, std::max(1e-4, 2 * dn)))  // the specular term may switch
        tol_sample_ref += s.scene.shading.specular * cls_ref[3] * s.light_sum;
    }
    const R4 weighted_ref = scaled(shaded_ref, w_ref);
    const double tol_weighted_ref =
        w_ref * tol_sample_ref + s.tol_visibility(t.object) * (*std::max_element(shaded_ref.begin(), shaded_ref.end()));
    if (t.fate == SampleFate::Transparent) {
      EXPECT_TRUE(cls[0] == 0 && cls[1] == 0 && cls[2] == 0 && cls[3] == 0) << where;
    } else {
      EXPECT_EQ(t.fate, SampleFate::Composited) << where;
      ++totals.composited;
      if (shading) {
        EXPECT_TRUE(t.gradient_used) << where;
        // Phong of the golden's colour and gradient.
        if (near_terminator(s, t.gradient_object, 1e-4)) {
          ++totals.near_terminator;
        } else {
          const R4 shaded_stage = s.lighting.shade(cls, t.gradient_object);
          rep.check("shaded (stage)", max_abs(of(t.shaded), shaded_stage), s.tol_shade(cls), where);
          rep.check("shaded (end to end)", max_abs(of(t.shaded), shaded_ref), tol_sample_ref, where);
        }
      } else {
        EXPECT_EQ(std::memcmp(&t.shaded, &t.classified, sizeof t.shaded), 0) << where;
      }
      // The recurrence over the golden's weighted samples, in double.
      const R4 weighted = scaled(of(t.shaded), t.visibility);
      acc_stage = btf ? ref::back_to_front(acc_stage, weighted) : ref::front_to_back(acc_stage, weighted);
      ++steps;
    }
    // The reference's own recurrence takes every sample it finds visible;
    // its bound propagates to first order: front to back, C' = C + (1 - A) c
    // and A' = A + (1 - A) a give dC' <= dC + dA |c| + (1 - A) dc and
    // dA' <= dA (1 - a) + (1 - A) da; back to front, C' = c + (1 - a) C gives
    // dC' <= dc + da |C| + (1 - a) dC.
    const double cmax = *std::max_element(weighted_ref.begin(), weighted_ref.end());
    if (btf) {
      const double amax = *std::max_element(acc_ref.begin(), acc_ref.end());
      tol_acc_ref = tol_weighted_ref * (1 + amax) + (1 - weighted_ref[3]) * tol_acc_ref;
    } else {
      const double transmit = 1 - acc_ref[3];
      tol_acc_ref_colour = tol_acc_ref_colour + tol_acc_ref * cmax + transmit * tol_weighted_ref;
      tol_acc_ref = tol_acc_ref * (1 - weighted_ref[3]) + transmit * tol_weighted_ref;
    }
    acc_ref = btf ? ref::back_to_front(acc_ref, weighted_ref) : ref::front_to_back(acc_ref, weighted_ref);
    // Each float step rounds t = 1 - A (or 1 - a), the weighted sample, one
    // product and one sum per channel, all of magnitude <= 1 + Phong's gain;
    // earlier errors are multiplied by factors <= 1.
    const double tol_acc = 5 * kU * (1 + s.shade_per_colour()) * std::max(steps, 1);
    const R4 acc = of(t.after.acc);
    rep.check("accumulated (stage)", max_abs(acc, acc_stage), tol_acc, where);
    rep.check("accumulated (end to end)", max_abs(acc, acc_ref),
              tol_acc + (btf ? tol_acc_ref : std::max(tol_acc_ref, tol_acc_ref_colour)), where);
  }
  return totals;
}

// Traces a grid of rays over the base plane (those with samples) and checks
// each; requires enough composited samples that the comparison means something.
RayTotals check_frame(const Scene& scene, const Volume& vol, const std::string& name, int grid = 6) {
  const Setup s(scene, vol);
  const SampleProber prober(s.f, vol);
  Report rep;
  int rays = 0, samples = 0, composited = 0, near = 0, done = 0;
  for (int a = 1; a <= grid; ++a)
    for (int b = 1; b <= grid; ++b) {
      const int u = a * s.f.base_width / (grid + 1), v = b * s.f.base_height / (grid + 1);
      const RayTotals t = check_ray(s, prober, u, v, rep);
      rays += t.samples > 0;
      samples += t.samples;
      composited += t.composited;
      near += t.near_terminator;
      done += t.done;
    }
  const bool alpha = ops::alpha_mode(s.f.mode);
  std::printf("  %s: principal axis %c%s, %d rays, %d samples, %d composited, %d near a terminator\n", name.c_str(),
              "xyz"[s.f.perm[2]], s.f.flip_k ? " flipped" : "", rays, samples, composited, near);
  rep.print(name);
  EXPECT_GE(rays, grid * grid / 2) << name;
  if (alpha) {
    EXPECT_GE(composited, 150) << name << ": too few composited samples for a meaningful comparison";
    EXPECT_LE(near, composited / 50) << name;
  }
  return {samples, composited, near, done};
}

const Volume& cached(const std::string& spec) {
  static std::map<std::string, Volume> cache;
  auto it = cache.find(spec);
  if (it == cache.end()) it = cache.emplace(spec, load_volume(spec)).first;
  return it->second;
}

const char* const kMl = "builtin:marschner-lobb?bits=12&n=40";

// Post-classification, trilinear, shaded with three lights, sample-grid
// gradient, oblique views whose principal axis is each of x, y, z, and
// flipped (the ray travelling toward lower k).
TEST(GoldenSamples, ShadedObliqueViewsAlongEachAxis) {
  const Volume& vol = cached(kMl);
  struct View {
    Vec3d direction, up;
    int axis;
    bool flip;
  };
  const View views[] = {{{0.9, 0.35, -0.25}, {0, 1, 0}, 0, false},
                        {{0.3, -0.85, 0.4}, {0, 0, 1}, 1, true},
                        {{-0.3, 0.4, 0.85}, {0, 1, 0}, 2, false},
                        {{0.35, 0.25, -0.9}, {0, 1, 0}, 2, true}};
  for (const View& view : views) {
    const Scene s = shaded_scene(view.direction, view.up);
    const FrameSetup f = make_frame(s, vol);
    EXPECT_EQ(f.perm[2], view.axis);
    EXPECT_EQ(f.flip_k, view.flip);
    check_frame(s, vol, std::string("view along ") + "xyz"[view.axis] + (view.flip ? "-" : "+"));
  }
}

// Anisotropic voxels, a non-cubic 8-bit volume, the voxel-interpolated gradient.
TEST(GoldenSamples, AnisotropicSpacingVoxelInterpolatedGradient) {
  const Volume& vol = cached("builtin:shepp-logan?bits=8&dims=44x40x36&spacing=0.8,1.1,1.5");
  Scene s = shaded_scene({0.45, -0.3, 0.85}, {0, 1, 0});
  s.sampling.gradient = GradientEstimator::VoxelInterpolated;
  s.classification.points = {{0, 0.9, 0.5, 0.2, 0},
                             {2.0 / 4095, 0.9, 0.5, 0.2, 0},
                             {1500.0 / 4095, 0.8, 0.7, 0.5, 0.3},
                             {1, 1, 1, 0.9, 0.5}};
  check_frame(s, vol, "anisotropic, voxel-interpolated gradient");
  s.sampling.gradient = GradientEstimator::SampleGrid;
  check_frame(s, vol, "anisotropic, sample-grid gradient");
}

// Supersampling: planes between slices (wk != 0), Δ < Δ0 in the correction.
TEST(GoldenSamples, Supersampling) {
  const Volume& vol = cached(kMl);
  for (int S : {2, 4}) {
    Scene s = shaded_scene({-0.52, 0.31, -0.79}, {0, 1, 0});
    s.sampling.supersampling = S;
    check_frame(s, vol, "supersampling " + std::to_string(S), 4);
  }
}

// A clip plane with falloff (half-space, then a slab kept outside): the
// weight scales the samples in the ramp.
TEST(GoldenSamples, ClipPlaneWithFalloff) {
  const Volume& vol = cached(kMl);
  Scene s = shaded_scene({0.4, 0.5, 0.75}, {0, 1, 0});
  s.clip = {test::clip_plane({0.3, -0.5, 0.8}, -2, std::nullopt, ClipKeep::Inside, 6)};
  check_frame(s, vol, "clip half-space, falloff 6 mm");
  s.clip = {test::clip_plane({-0.6, 0.2, 0.7}, -5, 8.0, ClipKeep::Outside, 4)};
  check_frame(s, vol, "clip slab kept outside, falloff 4 mm");
}

// MIP and MinIP: the running extreme equals the maximum (minimum) of the
// sample values, which match the reference's field.
TEST(GoldenSamples, MaximumAndMinimumIntensity) {
  const Volume& vol = cached(kMl);
  for (CompositeMode m : {CompositeMode::Mip, CompositeMode::MinIp}) {
    Scene s = shaded_scene({0.6, -0.45, 0.65}, {0, 1, 0});
    s.compositing.mode = m;
    check_frame(s, vol, to_string(m));
  }
}

// Early ray termination: the samples after the ray's opacity reached the
// threshold leave its state as it was (and the pixel is still render_golden's).
TEST(GoldenSamples, EarlyTermination) {
  const Volume& vol = cached(kMl);
  Scene s = shaded_scene({0.47, 0.33, 0.82}, {0, 1, 0});
  s.compositing.early_termination = 0.97;
  EXPECT_GT(check_frame(s, vol, "early termination at 0.97").done, 100);
}

// Back to front: planes last to first, the state compared as the
// back-to-front recurrence C = c + (1 - a) C.
TEST(GoldenSamples, BackToFront) {
  const Volume& vol = cached(kMl);
  Scene s = shaded_scene({-0.35, -0.9, 0.3}, {0, 0, 1});
  s.compositing.mode = CompositeMode::BackToFront;
  check_frame(s, vol, "back to front");
}

}  // namespace
}  // namespace vpsim
