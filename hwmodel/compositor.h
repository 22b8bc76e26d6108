// Compositing: the ray states of the base plane in an SRAM (the compositing
// buffer), read, updated with the sample by the golden's steps, and written
// back; after the last plane, every ray is finished into the base-plane
// memory, P pixels per cycle.
//
// v1 holds the state of every base-plane ray (Wu x Wv entries); the
// slice-sized buffer addressed modulo the footprint, with rays flushed as the
// footprint moves past them, is the next refinement.
#pragma once

#include <optional>

#include "golden/image.h"
#include "golden/sample_ops.h"
#include "hwmodel/groups.h"
#include "hwmodel/stage.h"
#include "sim/sram.h"

namespace vpsim::hw {

template <int P>  // lanes (hwmodel/groups.h); instantiated in compositor.cpp for every P of kLaneCounts
class Compositor {
 public:
  Compositor(const sim::Clock& clock, const FrameSetup& frame, int last_plane);
  void tick(sim::Fifo<ShadedGroup<P>>& in);
  bool done() const { return flushed_ == size_t(frame_.base_width) * size_t(frame_.base_height); }
  const Image& base_plane() const { return base_; }
  bool flushing() const { return flushing_; }  // for traces
  size_t flushed() const { return flushed_; }
  sim::Sram<ops::RayState>& states() { return states_; }
  Activity activity;
  uint64_t composites = 0, samples = 0;
  std::optional<sim::StallInjector> stalls;

 private:
  // Inlined, so the ray state stays in registers from the SRAM read to the write.
  [[gnu::always_inline]] inline void update(ops::RayState& r, const ShadedGroup<P>& g, int q) const;
  const sim::Clock& clock_;
  const FrameSetup& frame_;
  int last_plane_;
  PlaneRegisters plane_;
  sim::Sram<ops::RayState> states_;
  Image base_;
  bool flushing_ = false;
  size_t flushed_ = 0;
};

}  // namespace vpsim::hw
