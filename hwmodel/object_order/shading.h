// The classification/shading module: classification, gradient-magnitude
// modulation, Phong shading and crop/clip visibility per lane, by the golden's
// functions (golden/arith/sample_ops.h). Instantiated in shading.cpp.
#pragma once

#include <optional>
#include <vector>

#include "golden/frame/frame.h"
#include "golden/arith/sample_ops.h"
#include "hwmodel/object_order/groups.h"
#include "hwmodel/object_order/stage.h"
#include "hwmodel/object_order/sections.h"

namespace vpsim::hw {

// Classification, gradient-magnitude modulation and Phong shading per lane,
// with crop/clip visibility from the fixed-point position registers. A lane
// holds a sample if its ray meets the volume there and its column is one of
// the section's outputs (the halo columns only served as neighbours).
template <int P, bool C>
class Shader final : public Stage {
 public:
  Shader(const sim::Clock& clock, const FrameSetup& frame, const std::vector<Section>& sections,
         sim::Fifo<GradientGroup<P, C>>& in, LinkTiming link);
  // Flattened: the per-sample operations (golden/arith/sample_ops.h) inline into the lane loop.
  [[gnu::flatten]] void tick();
  sim::Fifo<ShadedGroup<P>>& out() { return out_; }  // "link.shaded"
  void register_stats(sim::Registry& registry) override;
  void register_probes(ProbeBuilder& probes) const override;
  uint64_t lut_reads = 0;

 private:
  // The sample-grid columns whose lanes may hold a sample in a section and
  // plane, [lo, hi): in the plane's rays and the section's outputs (int64: the
  // outermost sections' output bounds are the ints' limits). Host-side, derived
  // once per section and plane rather than per group.
  struct Columns {
    int section = -1, plane = -1;
    int col0 = 0;  // the section's
    int64_t lo = 0, hi = 0;
  };
  const Columns& columns_of(const GroupPos& pos, const PlaneGeometry& pg);
  // The lanes of a group that hold a sample (bit q: lane q) into `o`; returns
  // the lanes classified. Crop/clip and alpha are constants of the loop, which
  // then tests neither per lane (most frames have no crop or clip planes).
  template <bool kCropped, bool kAlpha>
  [[gnu::always_inline]] uint64_t shade_lanes(const GradientGroup<P, C>& g, const PlaneGeometry& pg, int col0, int v,
                                              uint32_t lanes, ShadedGroup<P>& o) const;
  const FrameSetup& frame_;
  const std::vector<Section>& sections_;
  sim::Fifo<GradientGroup<P, C>>& in_;
  sim::Fifo<ShadedGroup<P>> out_;
  bool alpha_;    // classified and shaded here (preintegration shades in the compositor)
  bool cropped_;  // crop or clip planes; else every sample's visibility is 1
  PlaneRegisters plane_;
  Columns columns_;
};

}  // namespace vpsim::hw
