// Speed of the golden raycaster (a benchmark, not a test): Shepp–Logan 128³
// and 256³, shaded with one light, one thread and all threads.
// Run: build/tools/golden_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <string>
#include <thread>

#include "golden/frame/frame.h"
#include "golden/raycaster.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"
#include "tools/bench/phantom.h"

namespace {

using namespace vpsim;

using bench::phantom;

void BM_Golden(benchmark::State& state) {
  const int n = int(state.range(0));
  const int threads = int(state.range(1)) == 0 ? int(std::thread::hardware_concurrency()) : int(state.range(1));
  const Volume& vol = phantom(n);
  const Scene scene = default_scene({"volume.source=\"builtin:shepp-logan?n=" + std::to_string(n) + "\"",
                                     "classification.points=[[0,0,0,0,0],[0.15,0.9,0.8,0.7,0.02],[0.4,1,0.9,0.8,0.3],[1,1,1,1,0.8]]"});
  const FrameSetup frame = make_frame(scene, vol);
  uint64_t samples = 0;
  for (auto _ : state) {
    const GoldenResult r = render_golden(frame, vol, threads);
    samples += r.stats.samples;
    benchmark::DoNotOptimize(r.base_plane.pixels.data());
  }
  state.counters["threads"] = threads;
  state.counters["samples_per_s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
  state.counters["samples_per_s_per_thread"] =
      benchmark::Counter(double(samples) / threads, benchmark::Counter::kIsRate);
}

BENCHMARK(BM_Golden)->Args({128, 1})->Args({128, 0})->Args({256, 1})->Args({256, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
