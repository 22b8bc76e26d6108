// Speed of the cycle-level hardware model on the host (a benchmark, not a
// test): the default scene on Shepp–Logan 128³ and 256³ with the vp500
// defaults (4 pipelines, skewed SDRAM), and a few hardware variants at 128³.
// Rates are per CPU second of the benchmark thread (the host may be shared).
// Run: build/tools/chip_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <string>

#include "golden/frame/frame.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"
#include "tools/bench/phantom.h"
#include "hwmodel/chip.h"

namespace {

using namespace vpsim;

using bench::phantom;

// range(0): volume size; range(1): pipelines; range(2): 1 = pre-classification; range(3): supersampling.
void BM_Chip(benchmark::State& state) {
  const int n = int(state.range(0));
  const Volume& vol = phantom(n);
  std::vector<std::string> options;
  if (state.range(2)) options.push_back("classification.order=\"pre\"");
  if (state.range(3) > 1) options.push_back("sampling.supersampling=" + std::to_string(state.range(3)));
  const FrameSetup frame = make_frame(default_scene(options), vol);
  hw::HwConfig config;
  config.pipelines = int(state.range(1));
  uint64_t samples = 0, cycles = 0;
  for (auto _ : state) {
    const hw::ChipResult r = hw::simulate(config, frame, vol);
    samples += r.samples;
    cycles += r.cycles;
    benchmark::DoNotOptimize(r.base_plane.pixels.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
  state.counters["cycles_per_s"] = benchmark::Counter(double(cycles), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_Chip)
    ->ArgNames({"n", "P", "pre", "S"})
    ->Args({128, 4, 0, 1})
    ->Args({256, 4, 0, 1})
    ->Args({128, 8, 0, 1})
    ->Args({128, 4, 1, 1})
    ->Args({128, 4, 0, 2})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
