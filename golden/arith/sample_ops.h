// The per-sample operations of a frame, composed from arith.h with the
// frame's tables and registers: classification, modulation and shading,
// crop/clip visibility, and the ray state the compositing buffer holds.
// The golden and the hardware model's units call these, so a sample that
// reaches a unit with the right operands gives the same bits in both.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <limits>
#include <vector>

#include "golden/arith/arith.h"
#include "golden/frame/frame.h"

namespace vpsim::ops {

using arith::Rgba;
using arith::Vec3f;

// Crop and clip: 0 drops the sample, otherwise its opacity weight.
inline float visibility(const FrameSetup& f, int64_t pi, int64_t pj, int64_t pk) {
  if (f.crop) {
    const int di = arith::crop_digit(pi, f.crop_lo[0], f.crop_hi[0]);
    const int dj = arith::crop_digit(pj, f.crop_lo[1], f.crop_hi[1]);
    const int dk = arith::crop_digit(pk, f.crop_lo[2], f.crop_hi[2]);
    if (!arith::crop_keeps(f.crop_mask, di, dj, dk)) return 0.0f;
  }
  float w = 1.0f;
  for (const arith::ClipRegisters& c : f.clips) {
    const int64_t d = arith::clip_distance(c, pi, pj, pk);
    w = w * arith::clip_weight(arith::clip_beyond(c, d), c.falloff);
  }
  return w;
}

inline bool needs_gradient(const FrameSetup& f) { return f.shading || f.gm_mode != GmMode::Off; }

// The interpolated sample as the datapath holds it (the sample format).
inline float sample_value(const FrameSetup& f, float interpolated) { return f.formats.sample.quantize(interpolated); }

// A physical gradient in the gradient format, each component.
// Out of line, as quantize_accumulators: the float path keeps its loops small.
[[gnu::noinline]] inline Vec3f quantize_gradient(const arith::NumberFormat& q, const Vec3f& g) {
  return {q.quantize(g.x), q.quantize(g.y), q.quantize(g.z)};
}
// The physical gradient from its three differences, in the gradient format.
inline Vec3f gradient_value(const FrameSetup& f, float gi, float gj, float gk) {
  const Vec3f g = arith::physical_gradient(gi, gj, gk, f.inv_spacing);
  return f.formats.gradient.binary32() ? g : quantize_gradient(f.formats.gradient, g);
}

inline Rgba classify_post(const FrameSetup& f, float value) {
  return arith::table_lookup(f.table.data(), int(f.table.size()), value, f.table_scale);
}
inline Rgba classify_preintegrated(const FrameSetup& f, float previous, float value) {
  return arith::preintegrated_lookup(f.preint_table.data(), f.preint_size, previous, value, f.preint_scale);
}
// Pre-classification: every voxel value's classified colour, by the same lookup.
inline std::vector<Rgba> voxel_colour_table(const FrameSetup& f, uint32_t max_value) {
  std::vector<Rgba> t(size_t(max_value) + 1);
  for (size_t x = 0; x < t.size(); ++x) t[x] = classify_post(f, float(x));
  return t;
}

// Gradient-magnitude modulation and Phong shading of a classified sample.
inline Rgba modulate_and_shade(const FrameSetup& f, Rgba c, const Vec3f& grad) {
  arith::GmFactors gm;
  if (f.gm_mode != GmMode::Off) {
    const float mag = arith::gradient_magnitude(grad);
    const float factor = f.gm_mode == GmMode::Step
                             ? (mag >= f.gm_threshold ? 1.0f : 0.0f)
                             : arith::table_lookup(f.gm_table.data(), int(f.gm_table.size()), mag, f.gm_scale);
    if (f.gm_opacity) gm.opacity = factor;
    if (f.gm_diffuse) gm.diffuse = factor;
    if (f.gm_specular) gm.specular = factor;
    if (f.gm_opacity) c = arith::scale_rgba(c, gm.opacity);
  }
  if (f.shading)
    c = arith::shade_phong(c, grad, f.lights.data(), int(f.lights.size()), f.material, f.view_vector, gm);
  return c;
}

// A fully transparent black sample stays exactly zero through modulation,
// shading and compositing: skipping it changes no bit. On the bits: a float is
// +-0 iff its bits but the sign are zero; tested as two 64-bit words (two
// channels each), which lets a vector of the four stay a vector (most samples
// of a frame are such).
inline bool transparent_black(const Rgba& c) {
  const auto bits = std::bit_cast<std::array<uint64_t, 2>>(c);
  return ((bits[0] | bits[1]) & 0x7fffffff'7fffffffu) == 0;
}

inline bool alpha_mode(CompositeMode m) { return m == CompositeMode::FrontToBack || m == CompositeMode::BackToFront; }

// The state each ray carries from plane to plane (the compositing buffer).
struct RayState {
  Rgba acc;
  float extreme = 0;   // MIP / MinIP, and LMIP's fallback maximum
  float local = 0;     // LMIP: the running local maximum above the threshold
  float previous = 0;  // preintegration: the previous sample's value
  bool any = false, done = false, above = false, has_previous = false;
};

// One kept sample of a MIP-family mode into the ray's state.
inline void accumulate_value(const FrameSetup& f, RayState& r, float s) {
  switch (f.mode) {
    case CompositeMode::Mip:
      r.extreme = r.any ? std::max(r.extreme, s) : s;
      break;
    case CompositeMode::MinIp:
      r.extreme = r.any ? std::min(r.extreme, s) : s;
      break;
    case CompositeMode::Lmip:
      r.extreme = r.any ? std::max(r.extreme, s) : s;
      if (!r.above) {
        if (s >= f.lmip_threshold) {
          r.above = true;
          r.local = s;
        }
      } else if (s >= r.local) {
        r.local = s;
      } else {
        r.done = true;  // first local maximum above the threshold found
      }
      break;
    default:
      break;
  }
  r.any = true;
}

// How a frame's samples blend into their rays, read from the frame once, so
// a loop over samples keeps it in registers instead of reloading the frame's.
struct Blend {
  bool back_to_front = false;
  // The accumulators' formats when either is fixed point (rounded after
  // every step); null in binary32, so the float path pays one test.
  const arith::Formats* quantize = nullptr;
  // Early termination's opacity; NaN when off (no opacity compares >= NaN),
  // so the per-sample test is one compare.
  float termination = std::numeric_limits<float>::quiet_NaN();
};
inline Blend blend_of(const FrameSetup& f) {
  Blend b;
  b.back_to_front = f.mode == CompositeMode::BackToFront;
  if (f.early_termination > 0.0f) b.termination = f.early_termination;
  if (!f.formats.accumulator_rgb.binary32() || !f.formats.accumulator_alpha.binary32()) b.quantize = &f.formats;
  return b;
}

// The ray's colour and opacity in the accumulator formats.
// By value: the float path's colour never has to leave its registers.
[[gnu::noinline]] inline Rgba quantize_accumulators(const arith::Formats& q, Rgba acc) {
  return {q.accumulator_rgb.quantize(acc.r), q.accumulator_rgb.quantize(acc.g), q.accumulator_rgb.quantize(acc.b),
          q.accumulator_alpha.quantize(acc.a)};
}

// A shaded sample (before its clip weight) into the ray's colour.
inline void composite(const Blend& b, RayState& r, Rgba c, float weight) {
  if (weight != 1.0f) c = arith::scale_rgba(c, weight);
  if (b.back_to_front) {
    arith::composite_back_to_front(r.acc, c);
    if (b.quantize) [[unlikely]]
      r.acc = quantize_accumulators(*b.quantize, r.acc);
  } else {
    arith::composite_front_to_back(r.acc, c);
    if (b.quantize) [[unlikely]]
      r.acc = quantize_accumulators(*b.quantize, r.acc);
    if (r.acc.a >= b.termination) r.done = true;
  }
}

// The base-plane pixel of a finished ray, in the pixel format.
inline Rgba finish_ray(const FrameSetup& f, const RayState& r) {
  Rgba p;
  if (alpha_mode(f.mode)) {
    p = r.acc;
  } else if (r.any) {
    const float m = (f.mode == CompositeMode::Lmip && r.above ? r.local : r.extreme) * f.value_to_unit;
    p = {m, m, m, 1.0f};
  }
  const arith::NumberFormat& q = f.formats.pixel;
  if (q.binary32()) return p;
  return {q.quantize(p.r), q.quantize(p.g), q.quantize(p.b), q.quantize(p.a)};
}

}  // namespace vpsim::ops
