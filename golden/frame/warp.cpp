// The 2D warp: base plane -> final image, by inverse mapping of pixel centres.
#include "golden/frame/warp.h"

#include <cmath>

#include "golden/input/errors.h"

namespace vpsim {

Affine2 Affine2::inverse() const {
  const double det = m[0] * m[4] - m[1] * m[3];
  VPSIM_CHECK(std::isfinite(det) && det != 0.0);
  const double a = m[4] / det, b = -m[1] / det, c = -m[3] / det, d = m[0] / det;
  Affine2 r;
  r.m = {a, b, -(a * m[2] + b * m[5]), c, d, -(c * m[2] + d * m[5])};
  return r;
}

namespace {

// Bilinear sample with texels at integer coordinates; texels outside the base
// plane are transparent, so the edge fades over one texel rather than
// smearing the border.
arith::Rgba sample(const Image& base, double u, double v) {
  // Reject far-away and NaN positions before any conversion to int.
  if (!(u > -1.0 && u < double(base.width) && v > -1.0 && v < double(base.height))) return {};
  const double fu = std::floor(u), fv = std::floor(v);
  const int iu = int(fu), iv = int(fv);
  const float wu = float(u - fu), wv = float(v - fv);
  if (iu >= 0 && iv >= 0 && iu + 1 < base.width && iv + 1 < base.height) {  // interior: no per-texel checks
    const arith::Rgba* row0 = &base.at(iu, iv);
    const arith::Rgba* row1 = row0 + base.width;
    return arith::bilinear(row0[0], row0[1], row1[0], row1[1], wu, wv);
  }
  auto texel = [&](int x, int y) {
    return x >= 0 && x < base.width && y >= 0 && y < base.height ? base.at(x, y) : arith::Rgba{};
  };
  return arith::bilinear(texel(iu, iv), texel(iu + 1, iv), texel(iu, iv + 1), texel(iu + 1, iv + 1), wu, wv);
}

}  // namespace

Image warp_to_image(const Image& base, const FrameSetup& frame) {
  Image out(frame.image_width, frame.image_height);
  const Affine2 inv = frame.base_to_image.inverse();
  const auto& bg = frame.background;
  // A plain loop: a few ms for 512² on one core, not worth threads.
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      const auto [u, v] = inv.apply(double(x), double(y));
      const arith::Rgba c = sample(base, u, v);
      const float t = 1.0f - c.a;
      out.at(x, y) = {c.r + t * bg[0], c.g + t * bg[1], c.b + t * bg[2], 1.0f};
    }
  }
  return out;
}

}  // namespace vpsim
