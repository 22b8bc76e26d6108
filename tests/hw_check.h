// Helpers of the hardware-model tests: run the chip and the golden on one
// case and compare the base planes bit for bit.
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "golden/frame/frame.h"
#include "golden/raycaster.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"
#include "hwmodel/chip.h"

namespace vpsim {

// "bit-exact", or the first differing pixel with both values.
inline std::string diff(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height) return "sizes differ";
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      if (std::memcmp(&a.at(x, y), &b.at(x, y), sizeof(arith::Rgba)) != 0) {
        std::ostringstream s;
        const auto &p = a.at(x, y), &q = b.at(x, y);
        s << "pixel (" << x << ", " << y << "): hw " << p.r << " " << p.g << " " << p.b << " " << p.a << " golden "
          << q.r << " " << q.g << " " << q.b << " " << q.a;
        return s.str();
      }
  return "bit-exact";
}

struct Case {
  std::string volume;
  std::vector<std::string> scene;
  hw::HwConfig hw;
};

inline hw::ChipResult check(const Case& c) {
  const Volume vol = load_volume(c.volume);
  const Scene scene = default_scene(c.scene);
  const FrameSetup frame = make_frame(scene, vol, c.hw.formats);
  const GoldenResult golden = render_golden(frame, vol, 1);
  hw::ChipResult r = hw::simulate(c.hw, frame, vol);
  EXPECT_EQ(diff(r.base_plane, golden.base_plane), "bit-exact") << c.volume;
  EXPECT_EQ(r.samples, golden.stats.samples);
  return r;
}

// Scene options that change the hardware's dataflow: every compositing mode,
// classification order, supersampling, nearest, shading off, modulation.
inline const std::vector<std::vector<std::string>> kModeOptions = {
    {"sampling.supersampling=2"},
    {"sampling.supersampling=4", "classification.order=\"pre\""},
    {"compositing.mode=\"back-to-front\""},
    {"compositing.mode=\"mip\""},
    {"compositing.mode=\"minip\""},
    {"compositing.mode=\"lmip\"", "compositing.lmip_threshold=0.4"},
    {"classification.order=\"preintegrated\""},
    {"classification.order=\"pre\"", "sampling.supersampling=2"},
    {"sampling.interpolation=\"nearest\""},
    {"shading.enabled=false"},
    {"classification.gradient_modulation.mode=\"step\"", "classification.gradient_modulation.threshold=0.3",
     "classification.gradient_modulation.diffuse=true"},
};

// A view along a random direction (a scene override).
inline std::string random_direction(std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(-1, 1);
  std::ostringstream d;
  d << "view.direction=[" << uni(rng) << "," << uni(rng) << "," << uni(rng) << "]";
  return d.str();
}

inline hw::HwConfig ideal(int pipelines = 4) {
  hw::HwConfig h;
  h.pipelines = pipelines;
  h.memory.ideal = true;
  return h;
}

inline double stat(const hw::ChipResult& r, const std::string& name) {
  for (const auto& e : r.stats)
    if (e.name == name) return e.value;
  ADD_FAILURE() << "no stat " << name;
  return 0;
}

}  // namespace vpsim
