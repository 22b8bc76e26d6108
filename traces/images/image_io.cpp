// The one file that includes OpenImageIO (and therefore must not include <fmt>).
#include "traces/images/image_io.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "golden/input/errors.h"
#include "golden/input/input_file.h"
#include "golden/input/memory_error.h"
#include "golden/input/quote.h"
#include "golden/input/stderr_capture.h"
#include "traces/files/atomic_file.h"

namespace vpsim {
namespace {

static_assert(sizeof(arith::Rgba) == 4 * sizeof(float), "Image pixels are passed to OIIO as float[4]");

// `format` picks the plugin: the temporary's name has no usable extension.
void write_oiio(const std::string& path, const char* format, const OIIO::ImageSpec& spec, const void* data) {
  with_atomic_file(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create(format);
    if (!out) fail_input("cannot write " + path + ": " + OIIO::geterror());
    if (!out->open(tmp, spec) || !out->write_image(spec.format, data) || !out->close())
      fail_input("cannot write " + path + ": " + out->geterror());
  });
}

uint8_t to_8bit(float v) {
  const float c = v > 0.0f ? std::min(v, 1.0f) : 0.0f;  // also maps NaN to 0
  return uint8_t(std::lround(c * 255.0f));
}

}  // namespace

void write_exr(const std::string& path, const Image& image) {
  OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::FLOAT);
  // OIIO stamps EXRs with the current time unless DateTime is set; empty
  // writes none, so the same image always gives the same bytes.
  spec.attribute("DateTime", "");
  write_oiio(path, "exr", spec, image.pixels.data());
}

void write_png(const std::string& path, const Image& image) {
  std::vector<uint8_t> rgb;
  rgb.reserve(image.pixels.size() * 3);
  for (const arith::Rgba& p : image.pixels) {
    rgb.push_back(to_8bit(p.r));
    rgb.push_back(to_8bit(p.g));
    rgb.push_back(to_8bit(p.b));
  }
  const OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
  write_oiio(path, "png", spec, rgb.data());
}

// Images to compare are at most the image budget (golden/frame/image.h): the
// header's size is checked before any pixel is allocated, and the file, at
// most 16 bytes a pixel (float RGBA, uncompressed) and 1 MiB, before OIIO
// opens it. libpng and others print to stderr before OIIO reports their
// failure: that text is captured, and OIIO's error is the message.
Image read_image(const std::string& path) {
  const std::string name = quote_input(path);
  check_input_file(path, path, kMaxImagePixels * sizeof(arith::Rgba) + (uint64_t(1) << 20), "images");
  StderrCapture quiet;
  // Keep stored values as they are: OIIO would otherwise premultiply PNG alpha.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) fail_input("cannot read image " + name + ": " + quote_message(OIIO::geterror()));
  const OIIO::ImageSpec& spec = in->spec();
  const int channels = std::min(spec.nchannels, 4);
  const uint64_t pixels = uint64_t(std::max(spec.width, 0)) * uint64_t(std::max(spec.height, 0));
  if (spec.width <= 0 || spec.height <= 0 || channels <= 0)
    fail_input("cannot read image " + name + ": it has no pixels (" + std::to_string(spec.width) + "x" +
               std::to_string(spec.height) + ", " + std::to_string(spec.nchannels) + " channels)");
  if (pixels > kMaxImagePixels)
    fail_input("image " + name + " is " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
               ", over the image budget of " + std::to_string(kMaxImagePixels) + " pixels (16384x16384)");
  const uint64_t floats = pixels * uint64_t(channels);
  std::vector<float> data = allocating("reading the " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                                           " image " + name,
                                       floats * sizeof(float), [&] { return std::vector<float>(size_t(floats)); });
  const bool read = allocating("reading the image " + name, floats * sizeof(float),
                               [&] { return in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, data.data()); });
  if (!read) fail_input("cannot read image " + name + ": " + quote_message(in->geterror()));
  quiet.finish();

  Image image(spec.width, spec.height);
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    const float* s = &data[i * size_t(channels)];
    arith::Rgba& p = image.pixels[i];
    switch (channels) {
      case 1: p = {s[0], s[0], s[0], 1.0f}; break;
      case 2: p = {s[0], s[0], s[0], s[1]}; break;
      case 3: p = {s[0], s[1], s[2], 1.0f}; break;
      default: p = {s[0], s[1], s[2], s[3]}; break;
    }
  }
  return image;
}

ImageComparison compare_images(const Image& a, const Image& b) {
  ImageComparison r;
  if (a.width != b.width || a.height != b.height) return r;
  r.same_size = true;

  // Bits, not values: -0 vs +0 or two NaNs differ here but not in OIIO's figures.
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    if (std::memcmp(&a.pixels[i], &b.pixels[i], sizeof(arith::Rgba)) == 0) continue;
    if (r.differing_pixels++ == 0) {
      r.first_x = int(i % size_t(a.width));
      r.first_y = int(i / size_t(a.width));
      r.first_a = a.pixels[i];
      r.first_b = b.pixels[i];
    }
  }
  r.bit_exact = r.differing_pixels == 0;
  if (a.pixels.empty()) {
    r.psnr = std::numeric_limits<double>::infinity();
    return r;
  }

  const OIIO::ImageSpec spec(a.width, a.height, 4, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf A(spec), B(spec);
  A.set_pixels(A.roi(), OIIO::TypeDesc::FLOAT, a.pixels.data());
  B.set_pixels(B.roi(), OIIO::TypeDesc::FLOAT, b.pixels.data());
  const auto c = OIIO::ImageBufAlgo::compare(A, B, 0.0f, 0.0f);
  r.psnr = c.PSNR;
  r.max_error = c.maxerror;
  r.max_x = c.maxx;
  r.max_y = c.maxy;
  r.max_channel = c.maxc;
  r.mean_error = c.meanerror;
  return r;
}

}  // namespace vpsim
