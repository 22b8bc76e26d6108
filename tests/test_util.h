// Shared helpers for tests: small volumes made in memory, a golden render in
// one call, PSNR, NaN checks and optional image dumps for debugging.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "golden/frame/frame.h"
#include "golden/frame/image.h"
#include "golden/raycaster.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"
#include "golden/frame/warp.h"

namespace vpsim::test {

using Rgb = std::array<double, 3>;

// A volume from a function of the voxel index (x, y, z), in voxel value
// units; values are rounded to nearest and clamped to [0, max].
inline Volume make_volume(std::array<int, 3> dims, std::array<double, 3> spacing, int bits,
                          const std::function<double(int, int, int)>& value) {
  Volume v;
  v.dims = dims;
  v.spacing = spacing;
  v.bits = bits;
  v.voxels.resize(v.voxel_count());
  const double max = v.max_value();
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x)
        v.voxels[v.index(x, y, z)] = uint16_t(std::clamp(std::round(value(x, y, z)), 0.0, max));
  v.source = "memory";
  v.source_type = "builtin";
  v.source_range = {0, max};
  v.window = {0, max};
  return v;
}

inline Volume constant_volume(std::array<int, 3> dims, int value, int bits = 8,
                              std::array<double, 3> spacing = {1, 1, 1}) {
  return make_volume(dims, spacing, bits, [=](int, int, int) { return double(value); });
}

// Transfer function: transparent below `lo`, opacity ramping linearly to
// `amax` at `hi` and staying there; colour ramps from c0 to c1 over [lo, hi].
inline std::vector<TfPoint> ramp_tf(double lo, double hi, double amax, Rgb c0 = {1, 0.6, 0.3},
                                    Rgb c1 = {0.9, 0.9, 1.0}) {
  return {{0, c0[0], c0[1], c0[2], 0}, {lo, c0[0], c0[1], c0[2], 0}, {hi, c1[0], c1[1], c1[2], amax},
          {1, c1[0], c1[1], c1[2], amax}};
}

struct Rendered {
  FrameSetup frame;
  GoldenResult golden;
  Image final_image;
};

// make_frame -> render_golden -> warp_to_image.
// The default scene seen from `direction`, size x size pixels, unshaded:
// up is +z when the view is nearly along y, else +y.
inline Scene unshaded_view(const Vec3d& direction, int size, const Vec3d& background) {
  Scene s = default_scene();
  s.view.direction = direction;
  s.view.up = std::abs(direction[1]) > 0.9 ? Vec3d{0, 0, 1} : Vec3d{0, 1, 0};
  s.view.width = s.view.height = size;
  s.view.background = background;
  s.shading.enabled = false;
  return s;
}

inline std::vector<TfPoint> constant_tf(double r, double g, double b, double a) {
  return {{0, r, g, b, a}, {1, r, g, b, a}};
}

// Object voxel coordinates of sample (u, v, p) of the frame.
inline std::array<double, 3> sample_position(const FrameSetup& f, int u, int v, int p) {
  const int64_t one = arith::kOne;
  return f.object_position(int64_t(u) * one - f.offset(0, p), int64_t(v) * one - f.offset(1, p), f.pos_k(p));
}

inline bool in_volume(const Volume& vol, const std::array<double, 3>& x) {
  for (int a = 0; a < 3; ++a)
    if (x[size_t(a)] < 0 || x[size_t(a)] > vol.dims[size_t(a)] - 1) return false;
  return true;
}

inline Rendered render(const Scene& scene, const Volume& volume, int threads = 1) {
  Rendered r;
  r.frame = make_frame(scene, volume);
  r.golden = render_golden(r.frame, volume, threads);
  r.final_image = warp_to_image(r.golden.base_plane, r.frame);
  return r;
}

inline std::vector<Rgb> rgb_of(const Image& image) {
  std::vector<Rgb> out;
  out.reserve(image.pixels.size());
  for (const arith::Rgba& p : image.pixels) out.push_back({p.r, p.g, p.b});
  return out;
}

// v / |v|, in double.
inline Vec3d normalized(Vec3d v) {
  const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / l, v[1] / l, v[2] / l};
}

inline ClipPlane clip_plane(Vec3d n, double distance, std::optional<double> thickness, ClipKeep keep,
                            double falloff) {
  ClipPlane c;
  c.normal = normalized(n);
  c.distance = distance;
  c.thickness = thickness;
  c.keep = keep;
  c.falloff = falloff;
  return c;
}

// The clip weight of a sample at voxel coordinates x, computed here
// independently of the golden (docs/scene.md "clip"): the product over the
// planes of 1 - beyond / falloff, clamped to [0, 1], where beyond is how far
// (mm, from the volume's centre along the unit normal) the sample lies past
// what the plane keeps: below `distance` (keep inside, no thickness), above
// it (keep outside), outside the slab [distance, distance + thickness] (keep
// inside) or inside it (keep outside, the distance to its nearer face).
inline double clip_weight(const std::vector<ClipPlane>& planes, const Volume& vol, const std::array<double, 3>& x) {
  double w = 1;
  for (const ClipPlane& c : planes) {
    const Vec3d n = normalized(c.normal);
    double d = 0;
    for (int a = 0; a < 3; ++a) d += n[a] * (x[a] - (vol.dims[a] - 1) / 2.0) * vol.spacing[a];
    const double lo = c.distance, hi = c.thickness ? lo + *c.thickness : lo;
    double beyond = 0;
    if (c.thickness)
      beyond = c.keep == ClipKeep::Inside ? std::max({lo - d, d - hi, 0.0})
                                          : (d <= lo || d >= hi ? 0 : std::min(d - lo, hi - d));
    else
      beyond = std::max(0.0, c.keep == ClipKeep::Inside ? lo - d : d - lo);
    w *= std::clamp(1 - beyond / c.falloff, 0.0, 1.0);
  }
  return w;
}

// PSNR = 20 log10(1 / RMS) over the RGB channels of two equal-sized images.
inline double psnr(const std::vector<Rgb>& a, const std::vector<Rgb>& b) {
  if (a.size() != b.size() || a.empty()) return -1e9;
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) sum += (a[i][k] - b[i][k]) * (a[i][k] - b[i][k]);
  const double rms = std::sqrt(sum / (3.0 * double(a.size())));
  return rms > 0 ? 20 * std::log10(1 / rms) : 1e9;
}

inline bool any_nan(const Image& image) {
  for (const arith::Rgba& p : image.pixels)
    if (std::isnan(p.r) || std::isnan(p.g) || std::isnan(p.b) || std::isnan(p.a)) return true;
  return false;
}

// When VPSIM_TEST_DUMP names a directory, writes `name`.ppm there (debugging aid).
inline void dump_ppm(const std::string& name, int width, int height, const std::vector<Rgb>& rgb) {
  const char* dir = std::getenv("VPSIM_TEST_DUMP");
  if (!dir || rgb.size() != size_t(width) * size_t(height)) return;
  const std::string path = std::string(dir) + "/" + name + ".ppm";
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fprintf(f, "P6\n%d %d\n255\n", width, height);
    for (const Rgb& p : rgb)
      for (int k = 0; k < 3; ++k) std::fputc(int(std::lround(std::clamp(p[k], 0.0, 1.0) * 255)), f);
    std::fclose(f);
  }
}

}  // namespace vpsim::test
