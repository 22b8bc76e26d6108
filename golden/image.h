// A float RGBA image, row-major, four floats per pixel. Used for the base
// plane (associated colour, the object of the bit-exact comparison) and for
// the final warped image.
#pragma once

#include <cstddef>
#include <vector>

#include "arith.h"

namespace vpsim {

struct Image {
  int width = 0, height = 0;
  std::vector<arith::Rgba> pixels;  // width * height

  Image() = default;
  Image(int w, int h) : width(w), height(h), pixels(size_t(w) * size_t(h)) {}
  arith::Rgba& at(int x, int y) { return pixels[size_t(y) * size_t(width) + size_t(x)]; }
  const arith::Rgba& at(int x, int y) const { return pixels[size_t(y) * size_t(width) + size_t(x)]; }
};

}  // namespace vpsim
