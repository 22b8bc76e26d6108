// The golden raycaster: shear-warp base-plane ray casting for orthographic
// views, slice plane by slice plane, exactly as the hardware computes it.
// Every arithmetic step is a call into arith.h.
#pragma once

#include <cstdint>
#include <memory>

#include "frame.h"
#include "image.h"
#include "volume.h"

namespace vpsim {

struct GoldenStats {
  uint64_t samples = 0;   // sample positions inside the volume (composited or cropped)
  uint64_t composited = 0;  // samples that reached compositing (not cropped/clipped away)
  uint64_t rays = 0;      // base-plane pixels with at least one sample
  double wall_s = 0;
};

struct GoldenResult {
  Image base_plane;  // base_width x base_height, associated RGBA
  GoldenStats stats;
};

// threads = 0: all hardware threads. The image is bit-identical for any count.
GoldenResult render_golden(const FrameSetup& frame, const Volume& volume, int threads = 0);

// One sample as the golden computes it, for tests: value, object-space
// gradient (value units per mm, object axes x, y, z) and whether the
// position lies inside the volume.
struct SampleProbe {
  bool inside = false;
  float value = 0;
  std::array<double, 3> gradient_object{0, 0, 0};
};
SampleProbe probe_sample(const FrameSetup& frame, const Volume& volume, int u, int v, int plane);

// The same, for many probes of one frame: prepares the volume once.
class SampleProber {
 public:
  SampleProber(const FrameSetup& frame, const Volume& volume);
  ~SampleProber();
  SampleProbe operator()(int u, int v, int plane) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vpsim
