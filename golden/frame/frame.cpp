// The driver: from a scene and a volume, everything the chip is loaded with.
#include "golden/frame/frame.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "golden/input/errors.h"
#include "golden/arith/transfer.h"

namespace vpsim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int64_t kMaxBasePlanePixels = int64_t(16384) * 16384;  // as the largest final image

// A number for messages: "1e-300", "0.5", "inf".
std::string text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Degrees to radians, reduced modulo 360 first (exactly: fmod is exact) so
// that any finite angle stays finite; angles within (-360, 360) are unchanged.
double radians(double degrees) { return std::fmod(degrees, 360.0) * kPi / 180; }

Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d scale(const Vec3d& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
Vec3d add(const Vec3d& a, const Vec3d& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
double dot3(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
// A finite non-zero vector of any magnitude made safe to square and to
// combine: where its length is beyond [1e-150, 1e150] (so that a·a, a cross
// product or a sum of a few would underflow or overflow) it is divided by
// its largest component. Ordinary vectors are returned as they are, so their
// bits do not change.
Vec3d tame(const Vec3d& a) {
  const double n = std::sqrt(dot3(a, a));
  if (n >= 1e-150 && n <= 1e150) return a;
  const double m = std::max({std::abs(a[0]), std::abs(a[1]), std::abs(a[2])});
  VPSIM_CHECK(m > 0 && std::isfinite(m));
  return {a[0] / m, a[1] / m, a[2] / m};
}

// Any finite non-zero vector normalises (see tame).
Vec3d normalize(const Vec3d& v) {
  const Vec3d a = tame(v);
  const double n = std::sqrt(dot3(a, a));
  VPSIM_CHECK(n > 0 && std::isfinite(n));
  return scale(a, 1.0 / n);
}

// The permuted axes for a principal axis k: the other two in cyclic order.
std::array<int, 3> permutation_for(int k) {
  switch (k) {
    case 0: return {1, 2, 0};
    case 1: return {2, 0, 1};
    default: return {0, 1, 2};
  }
}

// A vector of the object frame expressed in the permuted frame (+k along t).
arith::Vec3f to_permuted(const FrameSetup& f, const Vec3d& v) {
  const double vk = f.flip_k ? -v[f.perm[2]] : v[f.perm[2]];
  return {float(v[f.perm[0]]), float(v[f.perm[1]]), float(vk)};
}

std::vector<std::array<double, 4>> classification_rgba(const Scene::ClassificationSection& c) {
  if (!c.table_file.empty()) return read_tf_table_file(c.table_file, c.table_size);
  return sample_tf(c.points, c.table_size);
}

void set_geometry(FrameSetup& f, const Scene& scene, const Volume& vol, const ViewBasis& basis) {
  Vec3d dvox;
  for (int c = 0; c < 3; ++c) dvox[c] = basis.forward[c] / vol.spacing[c];
  int k = 0;
  for (int c = 1; c < 3; ++c)
    if (std::abs(dvox[c]) > std::abs(dvox[k])) k = c;
  f.perm = permutation_for(k);
  f.flip_k = dvox[k] < 0;
  for (int a = 0; a < 3; ++a) f.pdims[a] = vol.dims[f.perm[a]];

  f.interpolation = scene.sampling.interpolation;
  f.gradient = scene.sampling.gradient;
  f.supersampling = f.interpolation == Interpolation::Nearest ? 1 : scene.sampling.supersampling;
  if (f.interpolation == Interpolation::Nearest && scene.sampling.supersampling != 1)
    fail_input("sampling.interpolation = \"nearest\" requires sampling.supersampling = 1");
  const int S = f.supersampling;
  f.planes = (f.pdims[2] - 1) * S + 1;

  // Shear per plane in fixed point; the offsets never go negative.
  for (int a = 0; a < 2; ++a) {
    const double shear = dvox[f.perm[a]] / std::abs(dvox[k]);  // voxels of axis a per slice
    f.offset_d[a] = -std::llround(shear * double(arith::kOne) / S);
    f.offset_c[a] = f.offset_d[a] < 0 ? -f.offset_d[a] * (f.planes - 1) : 0;
  }
  const int64_t max_i = std::abs(f.offset_d[0]) * (f.planes - 1);
  const int64_t max_j = std::abs(f.offset_d[1]) * (f.planes - 1);
  // |shear| <= 1 (k is the principal axis), so the base plane is at most
  // (Ni + Nk - 1) x (Nj + Nk - 1) whatever the view.
  const int64_t base_w = ((max_i + arith::kHalf) >> arith::kFracBits) + f.pdims[0];
  const int64_t base_h = ((max_j + arith::kHalf) >> arith::kFracBits) + f.pdims[1];
  VPSIM_CHECK_LE(base_w, int64_t(f.pdims[0]) + f.pdims[2] - 1);
  VPSIM_CHECK_LE(base_h, int64_t(f.pdims[1]) + f.pdims[2] - 1);
  if (base_w * base_h > kMaxBasePlanePixels)
    fail_input("the base plane for volume dims " + std::to_string(vol.dims[0]) + "x" + std::to_string(vol.dims[1]) +
               "x" + std::to_string(vol.dims[2]) + " seen along " + "xyz"[k] + " would be " + std::to_string(base_w) +
               "x" + std::to_string(base_h) + " pixels, over the limit of " + std::to_string(kMaxBasePlanePixels) +
               " (16384^2)");
  f.base_width = int(base_w);
  f.base_height = int(base_h);

  const std::array<int64_t, 3> ostride{1, int64_t(vol.dims[0]), int64_t(vol.dims[0]) * vol.dims[1]};
  f.vox_stride = {ostride[f.perm[0]], ostride[f.perm[1]], f.flip_k ? -ostride[k] : ostride[k]};
  f.vox_base = f.flip_k ? int64_t(f.pdims[2] - 1) * ostride[k] : 0;

  // Δ: the physical length of one plane step along a ray.
  const double step_i = -double(f.offset_d[0]) / double(arith::kOne) * vol.spacing[f.perm[0]];
  const double step_j = -double(f.offset_d[1]) / double(arith::kOne) * vol.spacing[f.perm[1]];
  const double step_k = vol.spacing[k] / S;
  f.sample_spacing_mm = std::sqrt(step_i * step_i + step_j * step_j + step_k * step_k);
}

// A table's entries stored in the datapath's table formats.
void quantize_entries(std::vector<arith::Rgba>& table, const arith::Formats& fm) {
  if (fm.table_rgb.binary32() && fm.table_alpha.binary32()) return;
  for (arith::Rgba& e : table)
    e = {fm.table_rgb.quantize(e.r), fm.table_rgb.quantize(e.g), fm.table_rgb.quantize(e.b),
         fm.table_alpha.quantize(e.a)};
}

void set_classification(FrameSetup& f, const Scene& scene, const Volume& vol) {
  const auto& c = scene.classification;
  const double min_spacing = std::min({vol.spacing[0], vol.spacing[1], vol.spacing[2]});
  const double reference = c.reference_spacing > 0 ? c.reference_spacing : min_spacing;
  const double exponent = c.opacity_correction ? f.sample_spacing_mm / reference : 1.0;
  if (!(std::isfinite(exponent) && exponent > 0))
    fail_input("opacity correction: sample spacing " + text(f.sample_spacing_mm) +
               " mm over classification.reference_spacing " + text(reference) +
               " mm gives the exponent " + text(exponent) + ", not a finite positive number");
  const float vmax = float(vol.max_value());
  f.order = c.order;
  f.table = build_classification_table(classification_rgba(c), exponent);
  quantize_entries(f.table, f.formats);
  f.table_scale = float(c.table_size - 1) / vmax;
  if (c.order == ClassifyOrder::Preintegrated) {
    if (!c.table_file.empty())
      fail_input("classification.order = \"preintegrated\" needs classification.points, not a table_file");
    if (scene.compositing.mode != CompositeMode::FrontToBack)
      fail_input("classification.order = \"preintegrated\" requires compositing.mode = \"front-to-back\"");
    f.preint_size = c.preintegration_size;
    f.preint_table = build_preintegration_table(c.points, f.preint_size, exponent);
    quantize_entries(f.preint_table, f.formats);
    f.preint_scale = float(f.preint_size - 1) / vmax;
  }
  const auto& gm = c.gradient_modulation;
  f.gm_mode = gm.mode;
  f.gm_opacity = gm.mode != GmMode::Off && gm.opacity;
  f.gm_diffuse = gm.mode != GmMode::Off && gm.diffuse;
  f.gm_specular = gm.mode != GmMode::Off && gm.specular;
  f.gm_threshold = float(gm.threshold * vmax);
  if (gm.mode == GmMode::Table) {
    f.gm_table = build_gm_table(gm.points);
    f.gm_scale = float((kGmTableSize - 1) / (gm.points.back()[0] * vmax));
  }
}

void set_shading(FrameSetup& f, const Scene& scene, const Volume& vol, const ViewBasis& basis) {
  const auto& s = scene.shading;
  f.shading = s.enabled;
  f.material = {float(s.ambient), float(s.diffuse), float(s.specular), float(s.exponent)};
  const Vec3d toward_viewer = scale(basis.forward, -1.0);
  f.view_vector = to_permuted(f, toward_viewer);
  f.lights.clear();
  for (const Light& l : s.lights) {
    const Vec3d d = tame(l.direction);
    const Vec3d obj = normalize(add(add(scale(basis.right, d[0]), scale(basis.up, d[1])), scale(toward_viewer, d[2])));
    f.lights.push_back({to_permuted(f, obj), {float(l.color[0]), float(l.color[1]), float(l.color[2])}});
  }
  f.inv_spacing = {float(1.0 / vol.spacing[f.perm[0]]), float(1.0 / vol.spacing[f.perm[1]]),
                   float(1.0 / vol.spacing[f.perm[2]])};
}

void set_crop(FrameSetup& f, const Scene& scene) {
  const auto& c = scene.crop;
  f.crop = c.enabled;
  if (!c.enabled) return;
  const unsigned object_mask = c.preset != CropPreset::None ? crop_preset_mask(c.preset) : c.mask;
  const std::array<std::array<double, 2>, 3> bounds{c.x, c.y, c.z};
  for (int a = 0; a < 3; ++a) {
    // Positions lie in [0, N-1]: bounds clamped to [-1, N] classify every
    // position as the given ones do, and convert without overflow.
    const auto fixed = [&](double b) {
      return std::llround(std::clamp(b, -1.0, double(f.pdims[a])) * double(arith::kOne));
    };
    const int64_t lo = fixed(bounds[f.perm[a]][0]);
    const int64_t hi = fixed(bounds[f.perm[a]][1]);
    if (a == 2 && f.flip_k) {
      const int64_t top = int64_t(f.pdims[2] - 1) * arith::kOne;
      f.crop_lo[a] = top - hi;
      f.crop_hi[a] = top - lo;
    } else {
      f.crop_lo[a] = lo;
      f.crop_hi[a] = hi;
    }
  }
  // Re-index the 27 regions by permuted digits (a flipped axis swaps below/above).
  f.crop_mask = 0;
  for (int dk = 0; dk < 3; ++dk)
    for (int dj = 0; dj < 3; ++dj)
      for (int di = 0; di < 3; ++di) {
        std::array<int, 3> obj{};
        obj[f.perm[0]] = di;
        obj[f.perm[1]] = dj;
        obj[f.perm[2]] = f.flip_k ? 2 - dk : dk;
        if ((object_mask >> (obj[0] + 3 * obj[1] + 9 * obj[2])) & 1u) f.crop_mask |= 1u << (di + 3 * dj + 9 * dk);
      }
}

// The clip arithmetic is exact in int64 while every distance over the volume
// and every register stays below 2^61 (differences of two then fit).
void check_clip_range(size_t plane, const ClipPlane& p, const Volume& vol, const Vec3d& n) {
  const double unit = std::ldexp(1.0, arith::kClipFracBits), limit = std::ldexp(1.0, 61);
  double reach = 0;  // the largest |n·p| over the volume, mm
  for (int c = 0; c < 3; ++c) reach += std::abs(n[c]) * vol.spacing[c] * double(vol.dims[c]);
  const double extent = std::max({std::abs(p.distance), std::abs(p.distance + p.thickness.value_or(0.0)),
                                  p.falloff, reach});
  if (!(extent * unit < limit))
    fail_input("clip." + std::to_string(plane) + ": distances up to " + text(extent) +
               " mm (distance, thickness, falloff or the volume's extent along the normal) exceed the clip "
               "arithmetic's range of " + text(limit / unit) + " mm");
}

void set_clips(FrameSetup& f, const Scene& scene, const Volume& vol) {
  const double unit = std::ldexp(1.0, arith::kClipFracBits);
  f.clips.clear();
  for (const ClipPlane& p : scene.clip) {
    const Vec3d n = normalize(p.normal);
    check_clip_range(f.clips.size(), p, vol, n);
    arith::ClipRegisters r;
    for (int a = 0; a < 3; ++a) {
      const int c = f.perm[a];
      const int64_t coeff = std::llround(n[c] * vol.spacing[c] * std::ldexp(1.0, arith::kClipCoeffBits));
      const bool flipped = a == 2 && f.flip_k;
      r.coeff[a] = flipped ? -coeff : coeff;
      // Distances are from the volume centre; a flipped axis counts from its far end.
      r.constant += coeff * int64_t(f.pdims[a] - 1) * arith::kHalf * (flipped ? 1 : -1);
    }
    r.slab = p.thickness.has_value();
    r.keep_inside = p.keep == ClipKeep::Inside;
    r.lo = std::llround(p.distance * unit);
    r.hi = r.slab ? std::llround((p.distance + *p.thickness) * unit) : r.lo;
    r.falloff = std::llround(p.falloff * unit);
    f.clips.push_back(r);
  }
}

void set_warp(FrameSetup& f, const Scene& scene, const Volume& vol, const ViewBasis& basis) {
  f.image_width = scene.view.width;
  f.image_height = scene.view.height;
  f.background = {float(scene.view.background[0]), float(scene.view.background[1]),
                  float(scene.view.background[2])};
  // Base-plane pixel (u, v) is the ray through plane 0 at (u, v) - offset(0).
  auto image_of = [&](double u, double v) {
    const int64_t pi = std::llround(u * double(arith::kOne)) - f.offset(0, 0);
    const int64_t pj = std::llround(v * double(arith::kOne)) - f.offset(1, 0);
    return project_to_image(scene.view, vol, basis, f.object_position(pi, pj, 0));
  };
  const auto o = image_of(0, 0), ex = image_of(1, 0), ey = image_of(0, 1);
  f.base_to_image.m = {ex[0] - o[0], ey[0] - o[0], o[0], ex[1] - o[1], ey[1] - o[1], o[1]};
  // An extreme zoom or spacing makes the warp singular in double precision.
  const auto& m = f.base_to_image.m;
  const double det = m[0] * m[4] - m[1] * m[3];
  bool finite = std::isfinite(det) && det != 0 && std::isfinite(1.0 / det);
  for (double x : m) finite = finite && std::isfinite(x) && std::isfinite(x / det);
  if (!finite)
    fail_input("view.zoom = " + text(scene.view.zoom) + " with volume spacing " +
               text(vol.spacing[0]) + ", " + text(vol.spacing[1]) + ", " +
               text(vol.spacing[2]) + " mm makes the warp to the image singular (determinant " +
               text(det) + ")");
}

// Trilinear: floor of the position and its fraction as the weight; a sample
// counts only inside [0, N-1]. Nearest: the 26-connected template voxel
// (round half up) with zero weights, so bilinear() returns that voxel exactly.
void axis_geometry(int64_t offset, int n, bool nearest, int& shift, int64_t& frac,
                   float& w, int& lo, int& hi) {
  if (nearest) {
    shift = int((arith::kHalf - offset) >> arith::kFracBits);
    frac = 0;
    w = 0.0f;
    lo = -shift;
    hi = n - 1 - shift;
    return;
  }
  const int64_t neg = -offset;
  shift = int(neg >> arith::kFracBits);
  frac = neg & (arith::kOne - 1);
  w = arith::weight_of(frac);
  lo = -shift;
  hi = (frac == 0 ? n - 1 : n - 2) - shift;
}

}  // namespace

PlaneGeometry plane_geometry(const FrameSetup& f, int p) {
  PlaneGeometry g;
  const bool nearest = f.interpolation == Interpolation::Nearest;
  g.plane = p;
  g.t = f.slice_of(p);
  g.wk = f.formats.weight.quantize(arith::weight_of(f.frac_k(p)));
  g.pos_k = f.pos_k(p);
  axis_geometry(f.offset(0, p), f.pdims[0], nearest, g.shift_i, g.frac_i, g.wi, g.u_lo, g.u_hi);
  axis_geometry(f.offset(1, p), f.pdims[1], nearest, g.shift_j, g.frac_j, g.wj, g.v_lo, g.v_hi);
  g.wi = f.formats.weight.quantize(g.wi);
  g.wj = f.formats.weight.quantize(g.wj);
  return g;
}

std::array<double, 3> FrameSetup::object_position(int64_t pi, int64_t pj, int64_t pk) const {
  const double one = double(arith::kOne);
  std::array<double, 3> p{};
  p[perm[0]] = double(pi) / one;
  p[perm[1]] = double(pj) / one;
  p[perm[2]] = flip_k ? double(pdims[2] - 1) - double(pk) / one : double(pk) / one;
  return p;
}

ViewBasis view_basis(const Scene::ViewSection& view) {
  ViewBasis b;
  Vec3d up;
  if (view.direction) {
    b.forward = normalize(*view.direction);
    up = tame(view.up);
  } else {
    const double az = radians(view.azimuth), el = radians(view.elevation);
    const Vec3d eye{std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el)};
    b.forward = scale(eye, -1.0);
    // d(eye)/d(elevation): perpendicular to the eye direction at every elevation.
    up = {-std::sin(az) * std::sin(el), std::cos(el), -std::cos(az) * std::sin(el)};
  }
  b.right = normalize(cross(b.forward, up));
  b.up = cross(b.right, b.forward);
  const double roll = radians(view.roll);
  const Vec3d r = b.right, u = b.up;
  b.right = add(scale(r, std::cos(roll)), scale(u, std::sin(roll)));
  b.up = sub(scale(u, std::cos(roll)), scale(r, std::sin(roll)));
  return b;
}

std::array<double, 2> project_to_image(const Scene::ViewSection& view, const Volume& volume,
                                       const ViewBasis& basis, const std::array<double, 3>& voxel) {
  Vec3d p, extent;
  for (int c = 0; c < 3; ++c) {
    p[c] = (voxel[c] - 0.5 * (volume.dims[c] - 1)) * volume.spacing[c];
    extent[c] = (volume.dims[c] - 1) * volume.spacing[c];
  }
  double diag = std::sqrt(dot3(extent, extent));
  if (!(diag > 0)) diag = std::max({volume.spacing[0], volume.spacing[1], volume.spacing[2]});
  const double pixel = diag / (std::min(view.width, view.height) * view.zoom);
  return {0.5 * (view.width - 1) + dot3(p, basis.right) / pixel,
          0.5 * (view.height - 1) - dot3(p, basis.up) / pixel};
}

Volume load_scene_volume(const Scene& scene) {
  VolumeLoadOptions options;
  options.bits = scene.volume.bits;
  options.window = scene.volume.window;
  options.spacing = scene.volume.spacing;
  // Saturating: a max_mib beyond 2^44 MiB would overflow the conversion.
  const double max_bytes = scene.volume.max_mib * double(1 << 20);
  options.max_bytes = max_bytes < 0x1p64 ? uint64_t(max_bytes) : UINT64_MAX;
  return load_volume(scene.volume.source, options);
}

FrameSetup make_frame(const Scene& scene, const Volume& volume, const arith::Formats& formats) {
  VPSIM_CHECK(volume.dims[0] > 0 && volume.dims[1] > 0 && volume.dims[2] > 0);
  VPSIM_CHECK_EQ(volume.voxels.size(), volume.voxel_count());
  FrameSetup f;
  f.formats = formats;
  const ViewBasis basis = view_basis(scene.view);
  set_geometry(f, scene, volume, basis);
  set_classification(f, scene, volume);
  set_shading(f, scene, volume, basis);
  set_crop(f, scene);
  set_clips(f, scene, volume);
  f.mode = scene.compositing.mode;
  f.lmip_threshold = float(scene.compositing.lmip_threshold * volume.max_value());
  f.early_termination = float(scene.compositing.early_termination);
  f.value_to_unit = 1.0f / float(volume.max_value());
  set_warp(f, scene, volume, basis);
  return f;
}

}  // namespace vpsim
