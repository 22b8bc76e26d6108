// The golden raycaster: shear-warp base-plane ray casting for orthographic
// views, slice plane by slice plane, exactly as the hardware computes it.
// Every arithmetic step is a call into arith.h.
#pragma once

#include <cstdint>
#include <memory>

#include <vector>

#include "golden/frame/frame.h"
#include "golden/frame/image.h"
#include "golden/arith/sample_ops.h"
#include "golden/volumes/volume.h"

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

// What became of a sample on its ray, in the order the golden decides it:
// the fates after Invisible are the samples that reached compositing
// (GoldenStats::composited counts them).
enum class SampleFate {
  RayDone,       // the ray had terminated (early termination, LMIP's maximum found)
  Invisible,     // cropped or clipped away (visibility 0)
  Accumulated,   // MIP / MinIP / LMIP: its value went into the ray's extreme
  NoSegment,     // preintegration: the ray's first sample, no segment yet
  Transparent,   // classified fully transparent black: skipped, changes no bit
  Composited,    // modulated, shaded, weighted and composited into the ray
};

// One sample of a traced ray, with the intermediate values the golden
// computed for it (the fields past its fate keep their defaults, except the
// gradient, which the tracer computes for every sample with the golden's
// own function, for tests).
struct SampleTrace {
  int plane = 0;
  std::array<int64_t, 3> position{0, 0, 0};  // fixed point, permuted axes (pos_i, pos_j, pos_k)
  std::array<double, 3> object{0, 0, 0};     // object voxel coordinates (x, y, z)
  SampleFate fate = SampleFate::RayDone;
  float value = 0;
  float visibility = 0;                            // crop/clip weight
  bool gradient_used = false;                      // the step computed it (shading or modulation)
  std::array<double, 3> gradient_object{0, 0, 0};  // value units per mm, object axes
  arith::Rgba classified, shaded;                  // associated; shaded before the visibility weight
  ops::RayState after;                             // the ray's state after this sample
};

// The same, for many probes of one frame: prepares the volume once.
class SampleProber {
 public:
  SampleProber(const FrameSetup& frame, const Volume& volume);
  ~SampleProber();
  SampleProbe operator()(int u, int v, int plane) const;
  // Every sample of base-plane ray (u, v) in compositing order, through the
  // same per-sample step as render_golden: ops::finish_ray of the last
  // sample's state is render_golden's pixel (u, v), bit for bit.
  std::vector<SampleTrace> trace_ray(int u, int v) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vpsim
