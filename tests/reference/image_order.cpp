// The image-order reference raycaster (see image_order.h).
#include "tests/reference/image_order.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "golden/frame/frame.h"  // view_basis, project_to_image only

namespace vpsim::ref {
namespace {

using V3 = std::array<double, 3>;

V3 add(const V3& a, const V3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 mul(const V3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 unit(const V3& a) {
  const double l = std::sqrt(dot(a, a));
  if (!(l > 0)) throw std::invalid_argument("reference: zero-length vector");
  return mul(a, 1 / l);
}

double voxel_clamped(const Volume& v, int x, int y, int z) {
  x = std::clamp(x, 0, v.dims[0] - 1);
  y = std::clamp(y, 0, v.dims[1] - 1);
  z = std::clamp(z, 0, v.dims[2] - 1);
  return v.voxels[(size_t(z) * size_t(v.dims[1]) + size_t(y)) * size_t(v.dims[0]) + size_t(x)];
}

// The camera as an affine map: image = A voxel + b (A 2x3), inverted to rays.
struct Camera {
  V3 centre;              // volume centre, voxel index units
  V3 right, up, forward;  // voxel index units per mm along the view axes
  std::array<double, 2> centre_px;
  std::array<double, 4> inv;  // inverse of [A right, A up], row-major

  // The point of the ray of image point (x, y) through the view plane of the centre.
  V3 ray_origin(double x, double y) const {
    const double dx = x - centre_px[0], dy = y - centre_px[1];
    const double a = inv[0] * dx + inv[1] * dy, b = inv[2] * dx + inv[3] * dy;
    return add(centre, add(mul(right, a), mul(up, b)));
  }
};

Camera make_camera(const Scene::ViewSection& view, const Volume& volume) {
  const ViewBasis basis = view_basis(view);
  Camera cam;
  for (int a = 0; a < 3; ++a) cam.centre[a] = (volume.dims[a] - 1) / 2.0;
  auto per_voxel = [&](const Vec3d& mm) {
    return V3{mm[0] / volume.spacing[0], mm[1] / volume.spacing[1], mm[2] / volume.spacing[2]};
  };
  cam.right = per_voxel(unit(basis.right));
  cam.up = per_voxel(unit(basis.up));
  cam.forward = per_voxel(unit(basis.forward));
  auto project = [&](const V3& p) { return project_to_image(view, volume, basis, p); };
  cam.centre_px = project(cam.centre);
  // Columns of the linear part along right, up and forward.
  auto column = [&](const V3& d) {
    const auto p = project(add(cam.centre, d));
    return std::array<double, 2>{p[0] - cam.centre_px[0], p[1] - cam.centre_px[1]};
  };
  const auto cr = column(cam.right), cu = column(cam.up), cf = column(cam.forward);
  const double det = cr[0] * cu[1] - cu[0] * cr[1];
  if (!(std::abs(det) > 0)) throw std::invalid_argument("reference: degenerate projection");
  const double scale = std::sqrt(std::abs(det));
  // An orthographic camera projects the forward direction to a point.
  if (std::hypot(cf[0], cf[1]) > 1e-9 * scale)
    throw std::invalid_argument("reference: project_to_image is not orthographic along forward");
  // ... and is affine (checked at one off-axis point).
  const V3 q = add(cam.centre, add(mul(cam.right, 3.25), add(mul(cam.up, -1.5), mul(cam.forward, 2))));
  const auto pq = project(q);
  const double ex = cam.centre_px[0] + 3.25 * cr[0] - 1.5 * cu[0] + 2 * cf[0];
  const double ey = cam.centre_px[1] + 3.25 * cr[1] - 1.5 * cu[1] + 2 * cf[1];
  if (std::hypot(pq[0] - ex, pq[1] - ey) > 1e-9 * scale * 10)
    throw std::invalid_argument("reference: project_to_image is not affine");
  cam.inv = {cu[1] / det, -cu[0] / det, -cr[1] / det, cr[0] / det};
  return cam;
}

// Crop: 27-region mask over object axes, digits 0 below, 1 within, 2 above.
bool crop_keeps(const Scene::CropSection& crop, unsigned mask, const V3& p) {
  if (!crop.enabled) return true;
  const std::array<const std::array<double, 2>*, 3> bounds{&crop.x, &crop.y, &crop.z};
  int bit = 0, weight = 1;
  for (int a = 0; a < 3; ++a, weight *= 3) {
    const auto& b = *bounds[a];
    const int digit = p[a] < b[0] ? 0 : (p[a] <= b[1] ? 1 : 2);
    bit += digit * weight;
  }
  return (mask >> bit) & 1u;
}

// Clip planes: opacity weight, 1 where kept, ramping to 0 over the falloff.
double clip_weight(const std::vector<ClipPlane>& clips, const V3& mm) {
  double w = 1;
  for (const ClipPlane& c : clips) {
    const double d = dot(unit(c.normal), mm);
    const double lo = c.distance;
    double beyond = 0;
    const bool inside = c.keep == ClipKeep::Inside;
    if (c.thickness) {
      const double hi = lo + *c.thickness;
      if (inside)
        beyond = d < lo ? lo - d : (d > hi ? d - hi : 0);
      else
        beyond = (d <= lo || d >= hi) ? 0 : std::min(d - lo, hi - d);
    } else {
      beyond = inside ? std::max(0.0, lo - d) : std::max(0.0, d - lo);
    }
    if (beyond > 0) w *= (c.falloff > 0 && beyond < c.falloff) ? 1 - beyond / c.falloff : 0;
  }
  return w;
}

}  // namespace

double field(const Volume& v, const std::array<double, 3>& p) {
  int i0[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    const double fl = std::floor(p[a]);
    i0[a] = int(fl);
    f[a] = p[a] - fl;
  }
  double acc = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const double w = (dx ? f[0] : 1 - f[0]) * (dy ? f[1] : 1 - f[1]) * (dz ? f[2] : 1 - f[2]);
    if (w != 0) acc += w * voxel_clamped(v, i0[0] + dx, i0[1] + dy, i0[2] + dz);
  }
  return acc;
}

std::array<double, 3> field_gradient_mm(const Volume& v, const std::array<double, 3>& p) {
  V3 g;
  for (int a = 0; a < 3; ++a) {
    V3 plus = p, minus = p;
    plus[a] += 1;
    minus[a] -= 1;
    g[a] = (field(v, plus) - field(v, minus)) / (2 * v.spacing[a]);
  }
  return g;
}

namespace {
// Piecewise-linear over points sorted by value, clamped to the end points.
std::array<double, 4> transfer_sorted(const std::vector<TfPoint>& pts, double x) {
  auto rgba = [](const TfPoint& p) { return std::array<double, 4>{p.r, p.g, p.b, p.a}; };
  if (x <= pts.front().value) return rgba(pts.front());
  if (x >= pts.back().value) return rgba(pts.back());
  size_t i = 0;
  while (!(x >= pts[i].value && x < pts[i + 1].value)) ++i;
  const TfPoint &a = pts[i], &b = pts[i + 1];
  const double t = (x - a.value) / (b.value - a.value);
  return {a.r + t * (b.r - a.r), a.g + t * (b.g - a.g), a.b + t * (b.b - a.b), a.a + t * (b.a - a.a)};
}

std::vector<TfPoint> sorted_tf(const std::vector<TfPoint>& points) {
  if (points.empty()) throw std::invalid_argument("reference: empty transfer function");
  std::vector<TfPoint> pts = points;
  std::stable_sort(pts.begin(), pts.end(), [](const TfPoint& a, const TfPoint& b) { return a.value < b.value; });
  return pts;
}
}  // namespace

Rgba transfer(const std::vector<TfPoint>& points, double x) { return transfer_sorted(sorted_tf(points), x); }

namespace {
Rgba classify_sorted(const std::vector<TfPoint>& sorted, double x, double exponent) {
  const Rgba c = transfer_sorted(sorted, x);
  const double a = 1 - std::pow(1 - c[3], exponent);
  return {a * c[0], a * c[1], a * c[2], a};
}

unsigned crop_mask_of(const Scene& scene) {
  return scene.crop.preset == CropPreset::None ? scene.crop.mask : crop_preset_mask(scene.crop.preset);
}

// Crop and clip at voxel position p: 0 drops, else the clip weight.
double visibility_of(const Scene& scene, unsigned crop_mask, const Volume& volume, const V3& p) {
  if (!crop_keeps(scene.crop, crop_mask, p)) return 0;
  V3 mm;
  for (int a = 0; a < 3; ++a) mm[a] = (p[a] - (volume.dims[a] - 1) / 2.0) * volume.spacing[a];
  return clip_weight(scene.clip, mm);
}
}  // namespace

Rgba classify(const std::vector<TfPoint>& points, double x, double exponent) {
  return classify_sorted(sorted_tf(points), x, exponent);
}

double visibility(const Scene& scene, const Volume& volume, const std::array<double, 3>& p) {
  return visibility_of(scene, crop_mask_of(scene), volume, p);
}

Lighting::Lighting(const Scene& scene) : shading_(scene.shading) {
  const ViewBasis basis = view_basis(scene.view);
  const V3 right = unit(basis.right), up = unit(basis.up), fwd = unit(basis.forward);
  to_viewer_ = mul(fwd, -1);
  for (const Light& l : scene.shading.lights) {
    const V3 d = unit(add(add(mul(right, l.direction[0]), mul(up, l.direction[1])), mul(to_viewer_, l.direction[2])));
    lights_.push_back({d, {l.color[0], l.color[1], l.color[2]}});
  }
}

std::vector<std::array<double, 3>> Lighting::light_directions() const {
  std::vector<V3> out;
  for (const Light3& l : lights_) out.push_back(l.dir);
  return out;
}

// n = -g/|g|, only lights with n·L > 0 contribute; nothing but ambient where
// |g|² < 1e-12.
Rgba Lighting::shade(const Rgba& c, const std::array<double, 3>& g) const {
  double D[3] = {0, 0, 0}, S[3] = {0, 0, 0};
  const double g2 = dot(g, g);
  if (g2 >= 1e-12) {
    const V3 n = mul(g, -1 / std::sqrt(g2));
    const V3 r = sub(mul(n, 2 * dot(n, to_viewer_)), to_viewer_);
    for (const Light3& l : lights_) {
      const double nl = dot(n, l.dir);
      if (!(nl > 0)) continue;  // a light behind the surface adds neither term
      const double rl = dot(r, l.dir);
      const double spec = rl > 0 ? std::pow(rl, shading_.exponent) : 0;
      for (int k = 0; k < 3; ++k) {
        D[k] += nl * l.color[k];
        S[k] += spec * l.color[k];
      }
    }
  }
  Rgba out;
  for (int k = 0; k < 3; ++k)
    out[k] = c[k] * (shading_.ambient + shading_.diffuse * D[k]) + c[3] * shading_.specular * S[k];
  out[3] = c[3];
  return out;
}

Rgba front_to_back(const Rgba& acc, const Rgba& s) {
  const double t = 1 - acc[3];
  return {acc[0] + t * s[0], acc[1] + t * s[1], acc[2] + t * s[2], acc[3] + t * s[3]};
}

Rgba back_to_front(const Rgba& acc, const Rgba& s) {
  const double t = 1 - s[3];
  return {s[0] + t * acc[0], s[1] + t * acc[1], s[2] + t * acc[2], s[3] + t * acc[3]};
}

Image render(const Scene& scene, const Volume& volume, const Options& options) {
  const auto& cls = scene.classification;
  if (cls.order != ClassifyOrder::Post) throw std::invalid_argument("reference: post-classification only");
  if (!cls.table_file.empty()) throw std::invalid_argument("reference: TF points only");
  if (cls.gradient_modulation.mode != GmMode::Off) throw std::invalid_argument("reference: no gradient modulation");
  if (scene.sampling.interpolation != Interpolation::Trilinear) throw std::invalid_argument("reference: trilinear only");
  if (!cls.opacity_correction) throw std::invalid_argument("reference: needs opacity correction (own step)");

  const Scene::ViewSection& view = scene.view;
  const Camera cam = make_camera(view, volume);
  const double min_spacing = std::min({volume.spacing[0], volume.spacing[1], volume.spacing[2]});
  const double max_step = options.step_fraction * min_spacing;
  const double delta0 = cls.reference_spacing > 0 ? cls.reference_spacing : min_spacing;
  const double max_value = volume.max_value();
  const CompositeMode mode = scene.compositing.mode;
  const bool mip_family = mode == CompositeMode::Mip || mode == CompositeMode::MinIp || mode == CompositeMode::Lmip;

  const std::vector<TfPoint> tf = sorted_tf(cls.points);  // evaluated exactly per sample

  const Lighting lighting(scene);
  const bool shading = scene.shading.enabled;
  const unsigned crop_mask = crop_mask_of(scene);

  Image out;
  out.width = view.width;
  out.height = view.height;
  out.rgb.assign(size_t(out.width) * size_t(out.height), {0, 0, 0});
  out.alpha.assign(out.rgb.size(), 0);

  for (int py = 0; py < out.height; ++py) {
    for (int px = 0; px < out.width; ++px) {
      const V3 o = cam.ray_origin(px, py);
      // Slab intersection with the box [0, N-1]^3; s is in mm along forward.
      double s_in = -std::numeric_limits<double>::infinity(), s_out = std::numeric_limits<double>::infinity();
      bool miss = false;
      for (int a = 0; a < 3 && !miss; ++a) {
        const double hi = volume.dims[a] - 1;
        if (std::abs(cam.forward[a]) < 1e-15) {
          if (o[a] < 0 || o[a] > hi) miss = true;
          continue;
        }
        double s0 = (0 - o[a]) / cam.forward[a], s1 = (hi - o[a]) / cam.forward[a];
        if (s0 > s1) std::swap(s0, s1);
        s_in = std::max(s_in, s0);
        s_out = std::min(s_out, s1);
      }
      Rgba acc{0, 0, 0, 0};
      bool any = false;
      double mip = 0, minip = 1, lmip = -1, prev = -1;
      bool lmip_armed = false;
      if (!miss && s_out >= s_in) {
        const double length = s_out - s_in;
        const int n = std::max(1, int(std::ceil(length / max_step)));
        const double step = length / n;
        for (int m = 0; m < n; ++m) {
          V3 p = add(o, mul(cam.forward, s_in + (m + 0.5) * step));
          for (int a = 0; a < 3; ++a) p[a] = std::clamp(p[a], 0.0, double(volume.dims[a] - 1));
          const double w = visibility_of(scene, crop_mask, volume, p);
          if (w <= 0) continue;
          const double x = field(volume, p) / max_value;
          if (mip_family) {
            any = true;
            mip = std::max(mip, x);
            minip = std::min(minip, x);
            if (lmip < 0) {
              if (x >= scene.compositing.lmip_threshold) lmip_armed = true;
              if (lmip_armed && prev >= 0 && x < prev) lmip = prev;
              prev = x;
            }
            continue;
          }
          Rgba c = classify_sorted(tf, x, step / delta0);
          if (w * c[3] <= 0) continue;
          if (shading) c = lighting.shade(c, field_gradient_mm(volume, p));
          for (double& ch : c) ch *= w;
          acc = front_to_back(acc, c);
        }
      }
      if (mip_family && any) {
        double m = mode == CompositeMode::Mip ? mip : mode == CompositeMode::MinIp ? minip : 0;
        if (mode == CompositeMode::Lmip) m = lmip >= 0 ? lmip : (lmip_armed ? prev : mip);
        acc = {m, m, m, 1};
      }
      const size_t idx = size_t(py) * size_t(out.width) + size_t(px);
      for (int k = 0; k < 3; ++k) out.rgb[idx][k] = acc[k] + (1 - acc[3]) * view.background[k];
      out.alpha[idx] = acc[3];
    }
  }
  return out;
}

}  // namespace vpsim::ref
