#include "traces/images/image_quality.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "golden/input/errors.h"

namespace vpsim {

ImageQuality image_quality(const Image& image, const Image& reference) {
  VPSIM_CHECK(image.width == reference.width && image.height == reference.height);
  ImageQuality q;
  double sum = 0, sum_sq = 0;
  size_t beyond = 0;
  for (size_t k = 0; k < image.pixels.size(); ++k) {
    const arith::Rgba &a = image.pixels[k], &b = reference.pixels[k];
    double worst = 0;
    for (const auto& [x, y] : {std::pair{a.r, b.r}, {a.g, b.g}, {a.b, b.b}, {a.a, b.a}}) {
      const double e = std::fabs(std::clamp(double(x), 0.0, 1.0) - std::clamp(double(y), 0.0, 1.0));
      sum += e;
      sum_sq += e * e;
      worst = std::max(worst, e);
    }
    q.max_error_steps = std::max(q.max_error_steps, worst * 255.0);
    beyond += worst * 255.0 > 1.0;
  }
  const double n = double(image.pixels.size()) * 4.0;
  q.mean_error_steps = n > 0 ? sum / n * 255.0 : 0.0;
  q.psnr_db = sum_sq > 0 ? 10.0 * std::log10(n / sum_sq) : std::numeric_limits<double>::infinity();
  q.beyond_one_step = image.pixels.empty() ? 0.0 : double(beyond) / double(image.pixels.size());
  return q;
}

}  // namespace vpsim
