// A float RGBA image, row-major, four floats per pixel. Used for the base
// plane (associated colour, the object of the bit-exact comparison) and for
// the final warped image.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "golden/arith/arith.h"
#include "golden/input/memory_error.h"

namespace vpsim {

// The image budget: at most 16384² pixels (16 bytes each: 4 GiB), the
// largest final image and base plane a scene may ask for, and the largest
// image `vpsim compare` reads (docs/reliability.md "Limits").
inline constexpr uint64_t kMaxImagePixels = uint64_t(16384) * 16384;

struct Image {
  int width = 0, height = 0;
  std::vector<arith::Rgba> pixels;  // width * height

  Image() = default;
  Image(int w, int h) : width(w), height(h) {
    const uint64_t n = uint64_t(w) * uint64_t(h);
    allocating("a " + std::to_string(w) + "x" + std::to_string(h) + " image", n * sizeof(arith::Rgba),
               [&] { pixels.resize(size_t(n)); });
  }
  arith::Rgba& at(int x, int y) { return pixels[size_t(y) * size_t(width) + size_t(x)]; }
  const arith::Rgba& at(int x, int y) const { return pixels[size_t(y) * size_t(width) + size_t(x)]; }
};

}  // namespace vpsim
