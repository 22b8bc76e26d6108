// Speed of the simulation kernel (a benchmark, not a test): the example chain of
// sim/example_chain.h (producer, six stages, consumer, seven FIFOs, a watchdog
// check per cycle), in simulated cycles per host second, with and without random
// stalls, in both evaluation orders. BM_UncheckedTwoPhase is the same chain with
// bare two-phase FIFOs (no checks, stamps or stats; a commit loop per cycle): the
// floor this machine sets at the moment of the run, for comparison.
// Rates are per CPU second of this thread (not wall time): on a shared machine that
// is the stable number.
// Run: build/tools/sim_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>

#include "sim/example_chain.h"

namespace {

using vpsim::sim::example::Chain;
using vpsim::sim::example::Word;

template <bool kBackToFront>
void BM_Chain(benchmark::State& state) {
  Chain::Config c;
  c.items = 1u << 20;
  c.fifo_depth = size_t(state.range(0));
  c.stall_rate = double(state.range(1)) / 100.0;
  uint64_t cycles = 0;
  for (auto _ : state) {
    Chain chain(c);
    cycles += chain.run<kBackToFront>();
    benchmark::DoNotOptimize(chain.consumer.checksum);
  }
  state.counters["depth"] = double(c.fifo_depth);
  state.counters["stall_pct"] = double(state.range(1));
  state.counters["cycles_per_s"] = benchmark::Counter(double(cycles), benchmark::Counter::kIsRate);
}

BENCHMARK_TEMPLATE(BM_Chain, true)->ArgNames({"depth", "stall_pct"})->Args({4, 0})->Args({4, 10})->Args({2, 0})
    ->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK_TEMPLATE(BM_Chain, false)->ArgNames({"depth", "stall_pct"})->Args({4, 0})->Args({4, 10})
    ->Unit(benchmark::kMillisecond)->MinTime(1.0);

// Depth-4 FIFO with a current and a next count, committed at the end of each cycle.
struct BareFifo {
  std::array<Word, 4> buf{};
  unsigned head = 0, count = 0, next_head = 0, next_count = 0;
  bool can_pop() const { return count != 0; }
  bool can_push() const { return count != 4; }
  Word pop() {
    const Word v = buf[head];
    next_head = (head + 1) & 3;
    --next_count;
    return v;
  }
  void push(Word v) {
    buf[(head + count) & 3] = v;
    ++next_count;
  }
  void commit() {
    head = next_head;
    count = next_count;
  }
};

void BM_UncheckedTwoPhase(benchmark::State& state) {
  const Word items = 1u << 20;
  uint64_t cycles = 0;
  for (auto _ : state) {
    std::array<BareFifo, Chain::kStages + 1> q{};
    uint64_t sent = 0, received = 0, checksum = 0, now = 0;
    while (received < items) {
      if (q[Chain::kStages].can_pop()) {
        checksum = checksum * 1000003u + q[Chain::kStages].pop();
        ++received;
      }
      for (unsigned k = Chain::kStages; k-- > 0;)
        if (q[k].can_pop() && q[k + 1].can_push()) q[k + 1].push(vpsim::sim::example::stage_fn(q[k].pop(), k));
      if (sent < items && q[0].can_push()) q[0].push(Word(sent++));
      for (BareFifo& f : q) f.commit();
      ++now;
    }
    cycles += now;
    benchmark::DoNotOptimize(checksum);
  }
  state.counters["cycles_per_s"] = benchmark::Counter(double(cycles), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_UncheckedTwoPhase)->Unit(benchmark::kMillisecond)->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
