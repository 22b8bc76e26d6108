#include "hwmodel/chip.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <numeric>

#include "golden/input/errors.h"
#include "hwmodel/chip_parts.h"
#include "hwmodel/compositor.h"
#include "hwmodel/config_error.h"
#include "hwmodel/pipelines.h"
#include "hwmodel/sections.h"
#include "hwmodel/slice_memory.h"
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

// The chip built for P pipelines (a validated config.pipelines), its groups
// with colours (C) for pre-classification only.
template <int P, bool C>
ChipResult run(const HwConfig& config, const FrameSetup& frame, const Volume& volume,
               const std::function<void(double)>& progress, ChipObserver* observer,
               std::chrono::steady_clock::time_point start) {
  const int nk = frame.pdims[2];
  // Four slices for the plane, room for the slices that share bursts with
  // the next ones (so no burst is read twice), and two slices of prefetch
  // (without them the loader idles while a plane ends: docs/hwmodel.md).
  const int slots = std::min(nk, config.slice_slots ? config.slice_slots
                                                    : 4 + 2 * (burst_extent_k(config.memory, frame.perm[2]) - 1) + 2);

  // Compositing order: planes (and the slices they need) front to back, or back to front.
  const bool reverse = frame.mode == CompositeMode::BackToFront;
  std::vector<int> planes(static_cast<size_t>(frame.planes));
  std::vector<int> slices(static_cast<size_t>(nk));
  std::iota(planes.begin(), planes.end(), 0);
  std::iota(slices.begin(), slices.end(), 0);
  if (reverse) {
    std::reverse(planes.begin(), planes.end());
    std::reverse(slices.begin(), slices.end());
  }

  const std::vector<Section> sections = make_sections(frame, config.section_width, P, planes);
  const int groups = sections.front().groups;

  sim::Clock clock;
  sim::Stats stats;
  sim::Registry registry(stats);
  VoxelMemory memory(clock, config.memory, volume);
  SliceMemory slice_memory(clock, frame, P, slots, groups, volume.bits);
  SliceLoader loader(clock, frame, memory, slice_memory, slices, sections,
                     burst_extent_k(config.memory, frame.perm[2]));
  Sequencer<P, C> sequencer(frame, slice_memory, loader, planes, int(sections.size()), volume.max_value());
  InterpolateI<P, C> interp_i(frame);
  InterpolateJK<P, C> interp_jk(clock, frame, groups);
  Gradient<P, C> gradient(clock, frame, groups);
  Shader<P, C> shader(frame, sections);
  Compositor<P> compositor(clock, frame, sections, planes,
                           CompositorConfig{config.section_memory_bits, config.section_memory_states});

  // Each link holds the producing stage's pipeline registers (its latency)
  // plus link_fifo_depth groups of slack; the next stage may use a group that
  // latency after its push (the link's visibility latency, sim/fifo.h).
  const auto depth = [&](int latency) { return size_t(config.link_fifo_depth + latency); };
  const unsigned lane_bits = unsigned(32 * P), interp = unsigned(config.interpolation_latency);
  const unsigned column_bits = lane_bits * unsigned(ColumnGroup<P, C>::kRows);
  sim::Fifo<ColumnGroup<P, C>> columns(clock, "link.columns", depth(config.interpolation_latency), column_bits,
                                       interp);
  sim::Fifo<ColumnGroup<P, C>> lerped(clock, "link.lerped_i", depth(config.interpolation_latency), column_bits,
                                      interp);
  sim::Fifo<SampleGroup<P, C>> samples(clock, "link.samples", depth(config.interpolation_latency), lane_bits * 6,
                                    interp);
  sim::Fifo<GradientGroup<P, C>> gradients(clock, "link.gradients", depth(config.gradient_latency), lane_bits * 8,
                                        unsigned(config.gradient_latency));
  sim::Fifo<ShadedGroup<P>> shaded(clock, "link.shaded", depth(config.shading_latency), lane_bits * 9,
                                   unsigned(config.shading_latency));

  if (config.stall_rate > 0) {
    uint64_t s = config.seed;
    auto next_seed = [&s] { return s = s * 6364136223846793005ull + 1442695040888963407ull; };
    sequencer.stalls.emplace(next_seed(), config.stall_rate);
    interp_i.stalls.emplace(next_seed(), config.stall_rate);
    interp_jk.stalls.emplace(next_seed(), config.stall_rate);
    gradient.stalls.emplace(next_seed(), config.stall_rate);
    shader.stalls.emplace(next_seed(), config.stall_rate);
    compositor.stalls.emplace(next_seed(), config.stall_rate);
    memory.inject_response_stalls(next_seed(), config.stall_rate);
  }

  memory.register_stats(registry);
  slice_memory.register_stats(registry);
  loader.register_stats(registry);
  for (auto* f : {&columns, &lerped}) registry.add(*f);
  registry.add(samples);
  registry.add(gradients);
  registry.add(shaded);
  registry.add(interp_jk.beam_fifo());
  registry.add(gradient.beam1());
  registry.add(gradient.beam2());
  registry.add(compositor.states());
  sequencer.activity.register_stats(stats, "interp.sequencer");
  interp_i.activity.register_stats(stats, "interp.lerp_i");
  interp_jk.activity.register_stats(stats, "interp.lerp_jk");
  gradient.activity.register_stats(stats, "gradient");
  shader.activity.register_stats(stats, "shading");
  compositor.activity.register_stats(stats, "compositing");
  stats.add_counter("shading.lut_reads", "lookups", "classification table reads", &shader.lut_reads);
  compositor.register_stats(stats);
  registry.add_unit("interp.sequencer", [&] { return std::string(sequencer.done() ? "done" : "running"); });
  registry.add_unit("loader", [&] { return std::string(loader.done() ? "done" : "loading"); });

  std::unique_ptr<ChipProbes> probes;  // traces only
  if (observer) {
    probes = make_chip_probes<P, C>({clock, config, frame, planes, int(sections.size()), memory, slice_memory, loader, sequencer, interp_i,
                                  interp_jk, gradient, shader, compositor, columns, lerped, samples, gradients, shaded});
    observer->attach(*probes);
  }

  sim::Watchdog watchdog(clock, config.watchdog_cycles, &registry);
  auto work = [&] {  // the compositor's ray moves are progress too (a slow section memory)
    return sequencer.activity.busy + interp_i.activity.busy + interp_jk.activity.busy + gradient.activity.busy +
           shader.activity.busy + compositor.activity.busy + compositor.moves;
  };
  uint64_t last_work = 0;
  while (!compositor.done()) {
    // Consumers first; FIFO and SRAM rules make the order irrelevant to the result.
    compositor.tick(shaded);
    shader.tick(gradients, shaded);
    gradient.tick(samples, gradients);
    interp_jk.tick(lerped, samples);
    interp_i.tick(columns, lerped);
    sequencer.tick(columns);
    loader.tick();
    memory.tick();
    const uint64_t w = work();
    if (w != last_work || loader.made_progress()) {
      last_work = w;
      watchdog.progress();
    }
    watchdog.check();
    if (progress && clock.now > 0 && (clock.now & ((uint64_t(1) << 20) - 1)) == 0)
      progress(double(sequencer.planes_read()) / double(frame.planes * int(sections.size())));
    if (observer) observer->cycle(clock.now);
    ++clock.now;
  }
  if (observer) observer->finish(clock.now);

  ChipResult r;
  r.base_plane = compositor.base_plane();
  r.cycles = clock.now;
  r.samples = compositor.samples;
  r.sram_bits = slice_memory.storage_bits() + compositor.states().storage_bits();
  for (auto* f : {&columns, &lerped}) r.sram_bits += f->storage_bits();
  r.sram_bits += samples.storage_bits() + gradients.storage_bits() + shaded.storage_bits() +
                 interp_jk.beam_fifo().storage_bits() + gradient.beam1().storage_bits() +
                 gradient.beam2().storage_bits();
  r.stats = stats.snapshot();
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

template <int P>
ChipResult run_for(const HwConfig& config, const FrameSetup& frame, const Volume& volume,
                   const std::function<void(double)>& progress, ChipObserver* observer,
                   std::chrono::steady_clock::time_point start) {
  return carries_colours(frame) ? run<P, true>(config, frame, volume, progress, observer, start)
                                : run<P, false>(config, frame, volume, progress, observer, start);
}

}  // namespace

ChipResult simulate(const HwConfig& config, const FrameSetup& frame, const Volume& volume,
                    const std::function<void(double)>& progress, ChipObserver* observer) {
  const auto start = std::chrono::steady_clock::now();
  config.validate();
  check_supported(frame);
  static_assert(std::size(kLaneCounts) == 5 && kLaneCounts[4] == kMaxLanes);
  switch (config.pipelines) {
    case 1: return run_for<1>(config, frame, volume, progress, observer, start);
    case 2: return run_for<2>(config, frame, volume, progress, observer, start);
    case 4: return run_for<4>(config, frame, volume, progress, observer, start);
    case 8: return run_for<8>(config, frame, volume, progress, observer, start);
    case 16: return run_for<16>(config, frame, volume, progress, observer, start);
  }
  VPSIM_CHECK(!"pipelines passed validate()");
  return {};
}

}  // namespace vpsim::hw
