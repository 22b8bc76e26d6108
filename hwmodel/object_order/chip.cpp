// The object-order chip: its units, built in data-flow order, and the clock
// loop. Every unit registers its own stats, traces, progress and stall point
// (hwmodel/unit.h); this file keeps construction and the tick order only.
#include <algorithm>
#include <iterator>
#include <memory>
#include <numeric>
#include <vector>

#include "golden/input/errors.h"
#include "hwmodel/config_error.h"
#include "hwmodel/object_order/compositing.h"
#include "hwmodel/object_order/cycle_bound.h"
#include "hwmodel/object_order/gradient.h"
#include "hwmodel/object_order/interpolation.h"
#include "hwmodel/object_order/machine.h"
#include "hwmodel/object_order/sections.h"
#include "hwmodel/object_order/shading.h"
#include "hwmodel/object_order/slice_memory.h"
#include "hwmodel/probe_builder.h"
#include "hwmodel/voxel_memory/voxel_memory.h"
#include "sim/registry.h"
#include "sim/watchdog.h"

namespace vpsim::hw {

namespace {

void check_supported(const FrameSetup& f) {
  if (f.gradient == GradientEstimator::VoxelInterpolated)
    fail_input("sampling.gradient = \"voxel-interpolated\" is not modelled in hardware yet (golden only)");
  if (f.early_termination > 0.0f)
    fail_input("compositing.early_termination is golden only: the hardware composites every sample");
}

// Voxel slices that one burst spans along the principal axis: a plane needs
// four slices, and a burst's voxels of a slice without a slot are read again.
int burst_extent_k(const SdramConfig& m, int principal) {
  if (m.layout == VoxelLayout::Linear) return principal == 0 ? int(kBurstWords) : 1;
  return 2;
}

// Four slices for the plane, room for the slices that share bursts with the
// next ones (so no burst is read twice), and two slices of prefetch (without
// them the loader idles while a plane ends: docs/hwmodel.md).
int slice_slots(const HwConfig& config, const FrameSetup& frame) {
  return std::min(frame.pdims[2], config.slice_slots ? config.slice_slots
                                                     : 4 + 2 * (burst_extent_k(config.memory, frame.perm[2]) - 1) + 2);
}

// Planes (or the slices they need) in compositing order: front to back, or back to front.
std::vector<int> in_compositing_order(const FrameSetup& frame, int n) {
  std::vector<int> v(static_cast<size_t>(n));
  std::iota(v.begin(), v.end(), 0);
  if (frame.mode == CompositeMode::BackToFront) std::reverse(v.begin(), v.end());
  return v;
}

// The chip built for P pipelines (a validated config.pipelines), its groups
// with colours (C) for pre-classification only.
template <int P, bool C>
class Chip {
 public:
  Chip(const HwConfig& config, const FrameSetup& frame, const Volume& volume)
      : config_(config), frame_(frame), planes_(in_compositing_order(frame, frame.planes)),
        sections_(make_sections(frame, config.section_width, P, planes_)), groups_(sections_.front().groups),
        memory_(clock_, config.memory, volume),
        slices_(clock_, frame, P, slice_slots(config, frame), groups_, volume.bits),
        loader_(clock_, frame, memory_, slices_, in_compositing_order(frame, frame.pdims[2]), sections_,
                burst_extent_k(config.memory, frame.perm[2])),
        sequencer_(clock_, frame, slices_, loader_, planes_, int(sections_.size()), volume.max_value(),
                   link(config.interpolation_latency)),
        interp_i_(clock_, frame, groups_, sequencer_.out(), link(config.interpolation_latency)),
        interp_jk_(clock_, frame, groups_, interp_i_.out(), link(config.interpolation_latency)),
        gradient_(clock_, frame, groups_, interp_jk_.out(), link(config.gradient_latency)),
        shader_(clock_, frame, sections_, gradient_.out(), link(config.shading_latency)),
        compositor_(clock_, frame, sections_, planes_,
                    CompositorConfig{config.section_memory_bits, config.section_memory_states}, shader_.out()) {
    if (config.stall_rate > 0) {  // one seed per stall point, in the list's order
      uint64_t s = config.seed;
      auto next = [&s] { return s = s * 6364136223846793005ull + 1442695040888963407ull; };
      uint64_t seed = next();
      for (Unit* u : units_)
        if (u->inject_stalls(seed, config.stall_rate)) seed = next();
    }
    for (Unit* u : units_) u->register_stats(registry_);
    for (const Unit* u : units_) u->progress_counters(progress_);
  }

  ChipResult run(const std::function<void(double)>& progress, ChipObserver* observer) {
    std::unique_ptr<ChipProbes> probes;  // traces only
    if (observer) {
      probes = make_probes();
      observer->attach(*probes);
    }
    sim::Watchdog watchdog(clock_, config_.watchdog_cycles, &registry_);
    const double plane_count = double(frame_.planes) * double(sections_.size());
    uint64_t last_work = 0;
    while (!compositor_.done()) {
      tick();
      uint64_t w = 0;
      for (const uint64_t* c : progress_) w += *c;
      if (w != last_work) {
        last_work = w;
        watchdog.progress();
      }
      watchdog.check();
      if (progress && clock_.now > 0 && (clock_.now & ((uint64_t(1) << 20) - 1)) == 0)
        progress(double(sequencer_.planes_read()) / plane_count);
      if (observer) observer->cycle(clock_.now);
      ++clock_.now;
    }
    if (observer) observer->finish(clock_.now);

    ChipResult r;
    r.base_plane = compositor_.base_plane();
    r.cycles = clock_.now;
    r.samples = compositor_.samples;
    r.sram_bits = registry_.storage_bits();
    r.stats = stats_.snapshot();
    r.parts = clock_.parts;
    return r;
  }

 private:
  // Consumers first; FIFO and SRAM rules make the order irrelevant to the result.
  void tick() {
    compositor_.tick();
    shader_.tick();
    gradient_.tick();
    interp_jk_.tick();
    interp_i_.tick();
    sequencer_.tick();
    loader_.tick();
    memory_.tick();
  }

  // A stage's output link: its pipeline registers plus link_fifo_depth groups of slack.
  LinkTiming link(int latency) const { return {latency, config_.link_fifo_depth}; }

  std::unique_ptr<ChipProbes> make_probes() const {
    auto out = std::make_unique<ChipProbes>();
    ChipProbes& cp = *out;
    cp.clock_mhz = config_.clock_mhz();
    cp.pipelines = P;
    cp.planes = frame_.planes;
    cp.supersampling = frame_.supersampling;
    cp.plane_order = planes_;
    cp.sections = int(sections_.size());
    cp.section = [this] { return sequencer_.section(); };
    cp.planes_issued = [this] { return sequencer_.planes_read(); };
    cp.estimated_cycles = cycle_bound(config_, frame_);
    cp.signals.add_level("chip.cycle", 32, "pipeline clock cycle (low 32 bits)",
                         [this] { return clock_.now & 0xffffffffu; }, rate::kEveryCycle);
    ProbeBuilder b(cp);
    for (const Unit* u : units_) u->register_probes(b);
    return out;
  }

  const HwConfig& config_;
  const FrameSetup& frame_;
  const std::vector<int> planes_;         // compositing order
  const std::vector<Section> sections_;  // processing order; each renders every plane
  const int groups_;                     // per beam of a section
  sim::Clock clock_;
  sim::Stats stats_;
  sim::Registry registry_{stats_};
  // ---- The units, each built on the one before it.
  VoxelMemory memory_;
  SliceMemory slices_;
  SliceLoader loader_;
  Sequencer<P, C> sequencer_;
  InterpolateI<P, C> interp_i_;
  InterpolateJK<P, C> interp_jk_;
  Gradient<P, C> gradient_;
  Shader<P, C> shader_;
  Compositor<P> compositor_;
  // Every unit: its stats, traces, progress and stall seed go through this
  // list. The pipeline in data-flow order, then the memory side that feeds it.
  const std::vector<Unit*> units_{&sequencer_, &interp_i_, &interp_jk_, &gradient_, &shader_,
                                  &compositor_, &slices_,   &loader_,    &memory_};
  std::vector<const uint64_t*> progress_;  // the units' progress counters
};

template <int P>
ChipResult run_for(const HwConfig& config, const FrameSetup& frame, const Volume& volume,
                   const std::function<void(double)>& progress, ChipObserver* observer) {
  if (carries_colours(frame)) return Chip<P, true>(config, frame, volume).run(progress, observer);
  return Chip<P, false>(config, frame, volume).run(progress, observer);
}

class ObjectOrder final : public Machine {
 public:
  std::string_view name() const override { return "object-order"; }
  std::string_view description() const override {
    return "VolumePro-style: voxel slices through P lockstep pipelines, shear-warp base plane";
  }
  ChipResult run(const HwConfig& config, const FrameSetup& frame, const Volume& volume,
                 const std::function<void(double)>& progress, ChipObserver* observer) const override {
    check_supported(frame);
    static_assert(std::size(kLaneCounts) == 5 && kLaneCounts[4] == kMaxLanes);
    switch (config.pipelines) {
      case 1: return run_for<1>(config, frame, volume, progress, observer);
      case 2: return run_for<2>(config, frame, volume, progress, observer);
      case 4: return run_for<4>(config, frame, volume, progress, observer);
      case 8: return run_for<8>(config, frame, volume, progress, observer);
      case 16: return run_for<16>(config, frame, volume, progress, observer);
    }
    VPSIM_CHECK(!"pipelines passed validate()");
    return {};
  }
  uint64_t cycle_bound(const HwConfig& config, const FrameSetup& frame) const override {
    return hw::cycle_bound(config, frame);
  }
};

}  // namespace

const Machine& object_order_machine() {
  static const ObjectOrder machine;
  return machine;
}

}  // namespace vpsim::hw
