// How far an image is from a reference, in the units a display sees: 8-bit
// steps (1/255 of the [0, 1] range) per channel, over R, G, B and α, of the
// values clamped to [0, 1] as a display (and write_png) shows them: shading
// can take a colour above 1, which no display and no unorm pixel holds. What
// `vpsim run` reports for fixed number formats against the binary32 golden,
// and `vpsim compare` for any two images.
#pragma once

#include "golden/frame/image.h"

namespace vpsim {

struct ImageQuality {
  double psnr_db = 0;            // 10·log10(1 / mean squared error), peak 1.0; +inf when equal
  double max_error_steps = 0;    // largest |a − b|·255 of any channel
  double mean_error_steps = 0;   // mean |a − b|·255 over every channel
  double beyond_one_step = 0;    // share of pixels with a channel off by more than one step
};

// Images of the same size (VPSIM_CHECK).
ImageQuality image_quality(const Image& image, const Image& reference);

}  // namespace vpsim
