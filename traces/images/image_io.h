// Images in and out, and image comparison. The only part of vpsim that sees
// OpenImageIO: its headers bring a bundled fmt built without exceptions, so a
// file that also formats with fmt would abort on a bad format string instead of
// throwing. Every write is atomic (atomic_file.h).
#pragma once

#include <string>

#include "golden/frame/image.h"

namespace vpsim {

// OpenEXR, four 32-bit float channels RGBA: the bit-exact record (half
// floats would round the values).
void write_exr(const std::string& path, const Image& image);

// PNG, RGB 8 bit, alpha dropped: v8 = round(clamp(v, 0, 1) * 255), no gamma
// applied and no gamma chunk written. For looking at, never for comparing.
void write_png(const std::string& path, const Image& image);

// Any format OpenImageIO reads, as float RGBA: one channel is grey, two are
// grey + alpha, three are RGB with alpha 1, beyond four are ignored. Throws
// InputError naming the file if it cannot be read.
Image read_image(const std::string& path);

struct ImageComparison {
  bool same_size = false;  // when false nothing below is filled in
  bool bit_exact = false;  // every float of every pixel has the same bits
  // Error figures over all four channels (OpenImageIO's compare).
  double psnr = 0;         // dB, peak 1.0; +inf when no value differs
  double max_error = 0;
  int max_x = 0, max_y = 0, max_channel = 0;
  double mean_error = 0;
  long differing_pixels = 0;  // pixels with any channel's bits different
  // The first differing pixel in row-major order, when !bit_exact.
  int first_x = -1, first_y = -1;
  arith::Rgba first_a, first_b;
};

ImageComparison compare_images(const Image& a, const Image& b);

}  // namespace vpsim
