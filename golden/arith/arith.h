// The scalar arithmetic of vpsim: every operation that contributes to a pixel,
// as one small function with a fixed evaluation order. The golden raycaster
// and every hardware unit call these and nothing else, so the two compute each
// operation identically; a difference in the image is then a dataflow bug.
// The contract is documented in docs/numerics.md. Built with
// -ffp-contract=off: each operation below is rounded on its own.
#pragma once

#include <cmath>
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

namespace vpsim::arith {

// Fixed-point geometry: positions along the volume axes in units of 2^-kFracBits voxel.
inline constexpr int kFracBits = 16;
inline constexpr int64_t kOne = int64_t(1) << kFracBits;
inline constexpr int64_t kHalf = kOne >> 1;

struct Rgba {
  float r = 0, g = 0, b = 0, a = 0;
};

// Interpolation weight of a fixed-point fraction (exact in float).
inline float weight_of(int64_t frac) { return float(frac) * (1.0f / float(kOne)); }

// a + w (b - a): the one interpolation step.
inline float lerp(float a, float b, float w) { return a + w * (b - a); }

// Bilinear within one slice: along i first, then along j.
inline float bilinear(float v00, float v10, float v01, float v11, float wi, float wj) {
  return lerp(lerp(v00, v10, wi), lerp(v01, v11, wi), wj);
}

// Between slice k (b0) and k+1 (b1). wk == 0 returns b0 without reading b1,
// so the last slice needs no slice beyond it.
inline float between_slices(float b0, float b1, float wk) { return wk == 0.0f ? b0 : lerp(b0, b1, wk); }
// lerp over a vector of lanes sharing one weight (the hardware's pipelines),
// into a new vector, so that the compiler sees no aliasing and vectorises it.
template <size_t N>
std::array<float, N> lerp_lanes(const std::array<float, N>& a, const std::array<float, N>& b, float w) {
  std::array<float, N> o;
  for (size_t q = 0; q < N; ++q) o[q] = lerp(a[q], b[q], w);
  return o;
}
// between_slices for such a vector: the test is made once for all lanes.
template <size_t N>
std::array<float, N> between_slices(const std::array<float, N>& b0, const std::array<float, N>& b1, float wk) {
  return wk == 0.0f ? b0 : lerp_lanes(b0, b1, wk);
}

inline Rgba lerp(const Rgba& a, const Rgba& b, float w) {
  return {lerp(a.r, b.r, w), lerp(a.g, b.g, w), lerp(a.b, b.b, w), lerp(a.a, b.a, w)};
}
inline Rgba bilinear(const Rgba& v00, const Rgba& v10, const Rgba& v01, const Rgba& v11,
                     float wi, float wj) {
  return lerp(lerp(v00, v10, wi), lerp(v01, v11, wi), wj);
}
inline Rgba between_slices(const Rgba& b0, const Rgba& b1, float wk) {
  return wk == 0.0f ? b0 : lerp(b0, b1, wk);
}

// Central difference (f(+1) - f(-1)) / 2, in value units per voxel.
inline float central_difference(float minus, float plus) { return (plus - minus) * 0.5f; }

// Gradient in the permuted physical frame (value units per mm): per-axis
// difference times the inverse spacing of that axis.
struct Vec3f {
  float x = 0, y = 0, z = 0;
};
inline Vec3f physical_gradient(float gi, float gj, float gk, const Vec3f& inv_spacing) {
  return {gi * inv_spacing.x, gj * inv_spacing.y, gk * inv_spacing.z};
}
inline float dot(const Vec3f& a, const Vec3f& b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }
inline float gradient_magnitude(const Vec3f& g) { return std::sqrt(dot(g, g)); }

// Table lookup with linear interpolation between entries. `scale` maps a value
// to a fractional table index; the index is clamped to the table.
template <typename T>
inline T table_lookup(const T* table, int size, float value, float scale) {
  float x = value * scale;
  if (!(x > 0.0f)) return table[0];  // also catches NaN
  const float last = float(size - 1);
  if (x >= last) return table[size - 1];
  const int i = int(x);
  return lerp(table[i], table[i + 1], x - float(i));
}
// Preintegrated lookup: bilinear in a size x size table indexed by
// (front, back) sample values; row-major with front along the row.
inline Rgba preintegrated_lookup(const Rgba* table, int size, float front, float back, float scale) {
  auto coord = [&](float v, int& i0, float& f) {
    float x = v * scale;
    const float last = float(size - 1);
    if (!(x > 0.0f)) x = 0.0f;
    if (x >= last) { i0 = size - 2; f = 1.0f; return; }
    i0 = int(x);
    f = x - float(i0);
  };
  int fi, bi;
  float ff, bf;
  coord(front, fi, ff);
  coord(back, bi, bf);
  const Rgba* row0 = table + size_t(bi) * size_t(size);
  const Rgba* row1 = row0 + size;
  return bilinear(row0[fi], row0[fi + 1], row1[fi], row1[fi + 1], ff, bf);
}

// Gradient-magnitude modulation factors (1 when off for that term).
struct GmFactors {
  float opacity = 1, diffuse = 1, specular = 1;
};

inline Rgba scale_rgba(const Rgba& c, float f) { return {c.r * f, c.g * f, c.b * f, c.a * f}; }

// Phong with directional lights, on an associated colour. n = -∇/|∇|; no
// diffuse or specular term where |∇|² is below kMinGradient2 (never a NaN).
// rgb' = rgb (ka + kd md D) + a ks ms S, over lights with n·L > 0:
// D = Σ (n·L) c_l, S = Σ max(0, R·L)^e c_l with R = 2 (n·V) n - V.
inline constexpr float kMinGradient2 = 1e-12f;
struct ShadingLight {
  Vec3f direction;  // unit, permuted physical frame, toward the light
  Vec3f color;
};
struct Material {
  float ambient = 0, diffuse = 0, specular = 0, exponent = 1;
};
inline Rgba shade_phong(const Rgba& c, const Vec3f& gradient, const ShadingLight* lights, int light_count,
                        const Material& m, const Vec3f& view, const GmFactors& gm) {
  float dr = 0, dg = 0, db = 0, sr = 0, sg = 0, sb = 0;
  const float g2 = dot(gradient, gradient);
  if (g2 >= kMinGradient2) {
    const float inv = 1.0f / std::sqrt(g2);
    const Vec3f n{-gradient.x * inv, -gradient.y * inv, -gradient.z * inv};
    const float nv = dot(n, view);
    const Vec3f r{2.0f * nv * n.x - view.x, 2.0f * nv * n.y - view.y, 2.0f * nv * n.z - view.z};
    for (int l = 0; l < light_count; ++l) {
      const ShadingLight& L = lights[l];
      const float nl = dot(n, L.direction);
      if (!(nl > 0.0f)) continue;  // a light behind the surface adds nothing
      dr = dr + nl * L.color.x;
      dg = dg + nl * L.color.y;
      db = db + nl * L.color.z;
      const float rl = dot(r, L.direction);
      if (rl > 0.0f) {
        const float s = std::pow(rl, m.exponent);
        sr = sr + s * L.color.x;
        sg = sg + s * L.color.y;
        sb = sb + s * L.color.z;
      }
    }
  }
  const float kd = m.diffuse * gm.diffuse;
  const float ks = m.specular * gm.specular * c.a;
  return {c.r * (m.ambient + kd * dr) + ks * sr, c.g * (m.ambient + kd * dg) + ks * sg,
          c.b * (m.ambient + kd * db) + ks * sb, c.a};
}

// Compositing steps on associated colours.
inline void composite_front_to_back(Rgba& acc, const Rgba& s) {
  const float t = 1.0f - acc.a;
  acc.r = acc.r + t * s.r;
  acc.g = acc.g + t * s.g;
  acc.b = acc.b + t * s.b;
  acc.a = acc.a + t * s.a;
}
inline void composite_back_to_front(Rgba& acc, const Rgba& s) {
  const float t = 1.0f - s.a;
  acc.r = s.r + t * acc.r;
  acc.g = s.g + t * acc.g;
  acc.b = s.b + t * acc.b;
  acc.a = s.a + t * acc.a;
}

// Crop: the region digit of a fixed-point position against inclusive
// bounds [lo, hi]: 0 below, 1 inside, 2 above.
inline int crop_digit(int64_t pos, int64_t lo, int64_t hi) { return pos < lo ? 0 : (pos <= hi ? 1 : 2); }
inline bool crop_keeps(unsigned mask, int di, int dj, int dk) { return (mask >> (di + 3 * dj + 9 * dk)) & 1u; }

// Clip planes. Plane coefficients carry kClipCoeffBits fraction bits (mm per
// voxel); times a position in 2^-kFracBits voxel they give a signed distance
// in 2^-kClipFracBits mm, exact in int64 however it is accumulated.
inline constexpr int kClipCoeffBits = 16;
inline constexpr int kClipFracBits = kFracBits + kClipCoeffBits;
struct ClipRegisters {
  int64_t coeff[3] = {0, 0, 0};  // per permuted axis
  int64_t constant = 0;          // distance at position 0
  int64_t lo = 0, hi = 0;        // kept range of the distance (slab); half-space keeps >= lo
  int64_t falloff = 0;           // ramp length; 0 = hard edge
  bool slab = false;
  bool keep_inside = true;
};
inline int64_t clip_distance(const ClipRegisters& c, int64_t pi, int64_t pj, int64_t pk) {
  return c.constant + c.coeff[0] * pi + c.coeff[1] * pj + c.coeff[2] * pk;
}
// Distance (>= 0) by which a point lies beyond what the plane keeps.
inline int64_t clip_beyond(const ClipRegisters& c, int64_t d) {
  if (c.slab) {
    if (c.keep_inside) return d < c.lo ? c.lo - d : (d > c.hi ? d - c.hi : 0);
    if (d <= c.lo || d >= c.hi) return 0;
    return std::min(d - c.lo, c.hi - d);
  }
  return c.keep_inside ? (d < c.lo ? c.lo - d : 0) : (d > c.lo ? d - c.lo : 0);
}
// Opacity weight: 1 where kept, ramping linearly to 0 over the falloff.
inline float clip_weight(int64_t beyond, int64_t falloff) {
  if (beyond <= 0) return 1.0f;
  if (beyond >= falloff) return 0.0f;
  return 1.0f - float(beyond) / float(falloff);
}

}  // namespace vpsim::arith
