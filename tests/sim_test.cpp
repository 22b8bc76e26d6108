// The simulation kernel (sim/): FIFO register semantics and space rule, SRAM ports,
// delay lines, stall injection, watchdog, stats, and the example chain's order
// independence.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sim/banked_sram.h"
#include "sim/clock.h"
#include "sim/delay.h"
#include "sim/error.h"
#include "sim/example_chain.h"
#include "sim/fifo.h"
#include "sim/host_memory.h"
#include "sim/registry.h"
#include "sim/sram.h"
#include "sim/stall.h"
#include "sim/stats.h"
#include "sim/watchdog.h"

namespace vpsim::sim {
namespace {

using example::Chain;
using example::Word;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// The message of the SimError that f throws ("" if none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const SimError& e) {
    return e.what();
  }
  return "";
}

// Values 0..n-1 through the six stages.
std::vector<Word> expected_output(Word n) {
  std::vector<Word> out;
  for (Word i = 0; i < n; ++i) {
    Word v = i;
    for (unsigned k = 0; k < Chain::kStages; ++k) v = example::stage_fn(v, k);
    out.push_back(v);
  }
  return out;
}

struct ChainResult {
  std::vector<Word> output;
  uint64_t cycles;
};

template <bool kBackToFront>
ChainResult run_chain(const Chain::Config& c) {
  Chain chain(c);
  std::vector<Word> out;
  out.reserve(c.items);
  chain.consumer.record = &out;
  const uint64_t cycles = chain.run<kBackToFront>();
  return {out, cycles};
}

// ---------------------------------------------------------------- Fifo

TEST(Fifo, PushedEntryVisibleOnlyNextCycle) {
  Clock clock;
  Fifo<int> f(clock, "t.f", 4, 32);
  EXPECT_FALSE(f.can_pop());
  f.push(7);
  EXPECT_FALSE(f.can_pop());  // cycle 0: pushed now, not visible
  EXPECT_EQ(f.size(), 1u);
  ++clock.now;
  ASSERT_TRUE(f.can_pop());
  EXPECT_EQ(f.front(), 7);
  f.push(8);  // pushed in cycle 1: behind 7, visible in cycle 2
  EXPECT_EQ(f.pop(), 7);
  EXPECT_FALSE(f.can_pop());
  ++clock.now;
  EXPECT_EQ(f.pop(), 8);
  EXPECT_TRUE(f.empty());
}

TEST(Fifo, LatencyDelaysVisibilityNotSpace) {
  Clock clock;
  Fifo<int> f(clock, "t.link", 3, 32, 3);  // a producer of three pipeline stages
  f.push(1);
  ++clock.now;
  f.push(2);
  for (; clock.now < 3; ++clock.now) {
    EXPECT_FALSE(f.can_pop());
    EXPECT_PRED2(contains, f.describe(), "front not yet visible");
    EXPECT_PRED2(contains, error_of([&] { f.drop(); }), "visible 3 cycles after their push");
  }
  ASSERT_TRUE(f.can_pop());  // cycle 3: the push of cycle 0
  EXPECT_EQ(f.pop(), 1);
  EXPECT_FALSE(f.can_pop());  // 2 was pushed in cycle 1
  f.push(3);
  EXPECT_FALSE(f.can_push());  // 1's slot frees only next cycle, as with latency 1
  EXPECT_EQ(f.peak_occupancy(), 3u);
  ++clock.now;
  EXPECT_EQ(f.pop(), 2);
  EXPECT_NE(error_of([] {
              Clock c;
              Fifo<int> z(c, "zero", 2, 8, 0);
            }),
            "");
}

TEST(Fifo, PushSlotIsAPushWrittenInPlace) {
  Clock clock;
  Fifo<int> f(clock, "t.f", 2, 32);
  f.push_slot() = 4;
  EXPECT_EQ(f.size(), 1u);
  EXPECT_FALSE(f.can_pop());  // visible next cycle, as a push
  f.push_slot() = 5;
  EXPECT_PRED2(contains, error_of([&] { (void)f.push_slot(); }), "push into a full fifo");
  ++clock.now;
  EXPECT_EQ(f.pop(), 4);
  EXPECT_EQ(f.pop(), 5);
  EXPECT_EQ(f.pushes(), 2u);
  EXPECT_EQ(f.peak_occupancy(), 2u);
}

TEST(Fifo, VisibleAndDropSeenPopTheHeadWithOneTest) {
  Clock clock;
  Fifo<int> f(clock, "t.f", 3, 32);
  EXPECT_EQ(f.visible(), nullptr);
  f.push(4);
  f.push(5);
  EXPECT_EQ(f.visible(), nullptr);  // pushed this cycle
  ++clock.now;
  const int* seen = f.visible();
  ASSERT_NE(seen, nullptr);
  EXPECT_EQ(*seen, 4);
  f.drop(*seen);
  EXPECT_EQ(f.pops(), 1u);
  EXPECT_PRED2(contains, error_of([&] { f.drop(*seen); }), "not the head");  // dropped already
  const int* second = f.visible();
  ASSERT_NE(second, nullptr);
  EXPECT_EQ(*second, 5);
  f.drop(*second);
  EXPECT_EQ(f.visible(), nullptr);
  EXPECT_TRUE(f.empty());
  // One slot: after a drop the head is the same slot, empty now.
  Fifo<int> one(clock, "t.one", 1, 32);
  one.push(7);
  ++clock.now;
  const int* only = one.visible();
  ASSERT_NE(only, nullptr);
  one.drop(*only);
  EXPECT_PRED2(contains, error_of([&] { one.drop(*only); }), "not the head");
  EXPECT_EQ(one.pops(), 1u);
}

TEST(Fifo, TryPushSlotPushesOnlyWithSpace) {
  Clock clock;
  Fifo<int> f(clock, "t.f", 2, 32);
  int* a = f.try_push_slot();
  ASSERT_NE(a, nullptr);
  *a = 1;
  int* b = f.try_push_slot();
  ASSERT_NE(b, nullptr);
  *b = 2;
  EXPECT_EQ(f.try_push_slot(), nullptr);  // full: no push
  EXPECT_EQ(f.pushes(), 2u);
  EXPECT_EQ(f.peak_occupancy(), 2u);
  ++clock.now;
  EXPECT_EQ(f.pop(), 1);
  EXPECT_EQ(f.try_push_slot(), nullptr);  // the popped slot frees next cycle
  ++clock.now;
  ASSERT_NE(f.try_push_slot(), nullptr);
  EXPECT_EQ(f.pop(), 2);
  EXPECT_EQ(f.size(), 1u);
}

TEST(Fifo, PopFreesSpaceOnlyNextCycle) {
  Clock clock;
  Fifo<int> f(clock, "t.f", 2, 8);
  f.push(1);
  f.push(2);
  EXPECT_FALSE(f.can_push());
  EXPECT_EQ(f.space(), 0u);
  ++clock.now;
  EXPECT_EQ(f.pop(), 1);
  EXPECT_FALSE(f.can_push());  // the popped slot is still in use this cycle
  EXPECT_PRED2(contains, error_of([&] { f.push(3); }), "occupancy 1/2, 1 popped this cycle");
  ++clock.now;
  EXPECT_TRUE(f.can_push());
  EXPECT_EQ(f.space(), 1u);
}

TEST(Fifo, SpaceDoesNotDependOnPushPopOrder) {
  // Start of cycle 1: one entry held, capacity 2. Push then pop, or pop then push:
  // the producer sees the same space either way, and the same final state.
  for (bool pop_first : {false, true}) {
    Clock clock;
    Fifo<int> f(clock, "t.f", 2, 8);
    f.push(1);
    ++clock.now;
    if (pop_first) {
      EXPECT_EQ(f.pop(), 1);
    }
    EXPECT_EQ(f.space(), 1u);
    f.push(2);
    EXPECT_FALSE(f.can_push());
    if (!pop_first) {
      EXPECT_EQ(f.pop(), 1);
    }
    EXPECT_FALSE(f.can_push());
    EXPECT_EQ(f.size(), 1u);
    EXPECT_EQ(f.peak_occupancy(), 2u);
  }
}

TEST(Fifo, PushIntoFullFailsNamingFifoCycleOccupancy) {
  Clock clock;
  clock.now = 41;
  Fifo<int> f(clock, "pipe0.beam", 2, 8);
  f.push(1);
  f.push(2);
  const std::string msg = error_of([&] { f.push(3); });
  EXPECT_PRED2(contains, msg, "pipe0.beam");
  EXPECT_PRED2(contains, msg, "cycle 41");
  EXPECT_PRED2(contains, msg, "2/2");
}

TEST(Fifo, PopWithoutVisibleEntryFailsNamingFifo) {
  Clock clock;
  Fifo<int> f(clock, "pipe1.slice", 3, 8);
  std::string msg = error_of([&] { f.drop(); });
  EXPECT_PRED2(contains, msg, "pipe1.slice");
  EXPECT_PRED2(contains, msg, "cycle 0");
  EXPECT_PRED2(contains, msg, "0/3");
  f.push(5);  // not visible until cycle 1
  msg = error_of([&] { f.front(); });
  EXPECT_PRED2(contains, msg, "pipe1.slice");
  EXPECT_PRED2(contains, msg, "1/3");
  EXPECT_NE(error_of([] {
              Clock c;
              Fifo<int> z(c, "zero", 0, 8);
            }),
            "");
}

TEST(Fifo, WrapsAroundAndCounts) {
  Clock clock;
  Fifo<int> f(clock, "t.f", 3, 10);
  int next_in = 0, next_out = 0;
  for (int cycle = 0; cycle < 100; ++cycle, ++clock.now) {
    if (f.can_pop()) {
      EXPECT_EQ(f.pop(), next_out++);
    }
    if (f.can_push()) f.push(next_in++);
  }
  EXPECT_EQ(f.pushes(), uint64_t(next_in));
  EXPECT_EQ(f.pops(), uint64_t(next_out));
  EXPECT_EQ(f.pushes() - f.pops(), f.size());
  EXPECT_EQ(f.peak_occupancy(), 2u);  // one in, one out per cycle: two slots in use
  EXPECT_EQ(f.storage_bits(), 30u);
}

// The rules written the slow, obvious way (occupancy at cycle start, pushes and pops
// of this cycle, a commit at the end), against the Fifo with random bursts of up to
// two pushes and two pops per cycle in random order.
TEST(Fifo, MatchesTwoPhaseReferenceUnderRandomTraffic) {
  for (size_t capacity : {1, 2, 3, 5, 8}) {
    Clock clock;
    Fifo<int> f(clock, "t.ref", capacity, 8);
    StallInjector coin(capacity, 0.5);
    std::vector<std::pair<int, uint64_t>> ref;  // value, cycle pushed
    size_t start = 0, pushed_now = 0;
    uint64_t peak = 0;
    int next_in = 0, next_out = 0;
    for (; clock.now < 3000; ++clock.now) {
      start = ref.size();
      pushed_now = 0;
      int pushes = int(coin.stall()) + int(coin.stall()), pops = int(coin.stall()) + int(coin.stall());
      while (pushes + pops > 0) {
        const bool do_pop = pops > 0 && (pushes == 0 || coin.stall());
        if (do_pop) {
          --pops;
          const bool can = !ref.empty() && ref.front().second < clock.now;
          ASSERT_EQ(f.can_pop(), can) << "cycle " << clock.now;
          ASSERT_EQ(f.visible() != nullptr, can) << "cycle " << clock.now;
          if (can) {
            if (coin.stall()) {
              EXPECT_EQ(f.pop(), next_out++);
            } else {  // the one-test consumer
              const int& seen = *f.visible();
              EXPECT_EQ(seen, next_out++);
              f.drop(seen);
            }
            ref.erase(ref.begin());
          }
        } else {
          --pushes;
          const size_t space = capacity - (start + pushed_now);
          ASSERT_EQ(f.space(), space) << "cycle " << clock.now;
          ASSERT_EQ(f.can_push(), space > 0) << "cycle " << clock.now;
          if (space > 0 && coin.stall()) {
            *f.try_push_slot() = next_in;  // the one-test producer
          } else if (space > 0) {
            f.push(next_in);
          } else {
            ASSERT_EQ(f.try_push_slot(), nullptr) << "cycle " << clock.now;
          }
          if (space > 0) {
            ref.emplace_back(next_in++, clock.now);
            ++pushed_now;
            peak = std::max<uint64_t>(peak, start + pushed_now);
          }
        }
      }
      ASSERT_EQ(f.size(), ref.size());
      ASSERT_EQ(f.peak_occupancy(), peak) << "cycle " << clock.now << " capacity " << capacity;
    }
    EXPECT_GT(f.pops(), 1000u);
  }
}

// Cycles for one producer and one consumer, each able to move one value per cycle,
// to pass n values through a single FIFO.
uint64_t pair_cycles(size_t capacity, int n) {
  Clock clock;
  Fifo<int> f(clock, "t.pair", capacity, 8);
  int sent = 0, received = 0;
  while (received < n) {
    if (f.can_pop()) {
      EXPECT_EQ(f.pop(), received);
      ++received;
    }
    if (sent < n && f.can_push()) f.push(sent++);
    ++clock.now;
  }
  return clock.now;
}

TEST(Fifo, CapacityOneHalvesThroughputCapacityTwoIsFull) {
  const int n = 1000;
  EXPECT_EQ(pair_cycles(1, n), uint64_t(2 * n));  // push t, pop t+1, push t+2, ...
  EXPECT_EQ(pair_cycles(2, n), uint64_t(n + 1));  // one value per cycle + one cycle latency
  EXPECT_EQ(pair_cycles(8, n), uint64_t(n + 1));
  // Same fact through the six-stage chain.
  Chain::Config c;
  c.items = 500;
  c.fifo_depth = 1;
  const uint64_t depth1 = run_chain<true>(c).cycles;
  c.fifo_depth = 2;
  const uint64_t depth2 = run_chain<true>(c).cycles;
  EXPECT_EQ(depth2, uint64_t(c.items + 7));  // producer, six stages, consumer: 7 hops
  EXPECT_GE(depth1, uint64_t(2 * c.items));
}

// ---------------------------------------------------------------- the example chain

TEST(Chain, OutputAndCyclesIndependentOfEvaluationOrder) {
  for (size_t depth : {1, 2, 3, 4}) {
    for (double rate : {0.0, 0.3}) {
      Chain::Config c;
      c.items = 2000;
      c.fifo_depth = depth;
      c.stall_rate = rate;
      c.seed = 7;
      const ChainResult back = run_chain<true>(c);
      const ChainResult front = run_chain<false>(c);
      EXPECT_EQ(back.output, expected_output(c.items)) << "depth " << depth << " rate " << rate;
      EXPECT_EQ(front.output, back.output) << "depth " << depth << " rate " << rate;
      EXPECT_EQ(front.cycles, back.cycles) << "depth " << depth << " rate " << rate;
    }
  }
}

TEST(Chain, RandomStallsChangeTimingNotData) {
  Chain::Config c;
  c.items = 3000;
  c.fifo_depth = 4;
  const ChainResult clean = run_chain<true>(c);
  EXPECT_EQ(clean.output, expected_output(c.items));
  EXPECT_EQ(clean.cycles, uint64_t(c.items + 7));
  std::vector<uint64_t> cycles;
  for (uint64_t seed : {1, 2, 3}) {
    c.seed = seed;
    c.stall_rate = 0.2;
    const ChainResult stalled = run_chain<true>(c);
    EXPECT_EQ(stalled.output, clean.output) << "seed " << seed;
    EXPECT_GT(stalled.cycles, clean.cycles) << "seed " << seed;
    EXPECT_EQ(run_chain<true>(c).cycles, stalled.cycles) << "deterministic for a seed";
    cycles.push_back(stalled.cycles);
  }
  EXPECT_TRUE(cycles[0] != cycles[1] || cycles[1] != cycles[2]) << "seeds should change the timing";
}

TEST(Chain, RegistersStatsOfFifosAndUnits) {
  Chain::Config c;
  c.items = 100;
  Chain chain(c);
  const uint64_t cycles = chain.run();
  EXPECT_EQ(chain.stats.value("chain.cycles"), double(cycles));
  EXPECT_EQ(chain.stats.value("chain.q3.pushes"), 100.0);
  EXPECT_EQ(chain.stats.value("chain.q3.pops"), 100.0);
  EXPECT_EQ(chain.stats.value("chain.q3.peak_occupancy"), 2.0);
  EXPECT_EQ(chain.stats.value("chain.q3.capacity"), 4.0);
  EXPECT_EQ(chain.stats.value("chain.q3.storage_bits"), 128.0);
  EXPECT_EQ(chain.stats.value("chain.s5.busy"), 100.0);
  EXPECT_EQ(chain.stats.value("chain.consumer.received"), 100.0);
}

// ---------------------------------------------------------------- watchdog

TEST(Watchdog, FiresWithDumpNamingTheStuckFifo) {
  Chain::Config c;
  c.items = 100;
  c.watchdog_limit = 50;
  Chain chain(c);
  StallInjector blocked(1, 1.0);  // the consumer never takes anything
  chain.consumer.stall = &blocked;
  const std::string msg = error_of([&] { chain.run(); });
  EXPECT_PRED2(contains, msg, "no progress for 51 cycles at cycle 51");
  EXPECT_PRED2(contains, msg, "chain.q6");
  EXPECT_PRED2(contains, msg, "4/4 entries");
  EXPECT_PRED2(contains, msg, "waiting for output space");
  EXPECT_PRED2(contains, msg, "received 0/100");
}

TEST(Watchdog, ProgressResetsTheCount) {
  Clock clock;
  Watchdog w(clock, 10);
  for (int i = 0; i < 100; ++i, ++clock.now) {
    if (i % 10 == 0) w.progress();
    w.check();
  }
  clock.now = w.last_progress() + 10;
  EXPECT_NO_THROW(w.check());
  ++clock.now;
  EXPECT_PRED2(contains, error_of([&] { w.check(); }), "no progress for 11 cycles");
}

// ---------------------------------------------------------------- Sram

TEST(Sram, ReadReturnsValueFromStartOfCycle) {
  Clock clock;
  Sram<int> s(clock, "pipe0.lut", 16, 12, 1, 1);
  s.write(3, 10);
  EXPECT_EQ(s.read(3), 0);  // same cycle: the write lands at the end of it
  EXPECT_EQ(s.peek(3), 0);
  ++clock.now;
  EXPECT_EQ(s.peek(3), 10);
  s.write(3, 20);
  EXPECT_EQ(s.read(3), 10);  // read-before-write whatever the order of the calls
  ++clock.now;
  EXPECT_EQ(s.read(3), 20);
  EXPECT_EQ(s.reads(), 3u);
  EXPECT_EQ(s.writes(), 2u);
  EXPECT_EQ(s.storage_bits(), 16u * 12u);
  s.preload(5, 99);
  EXPECT_EQ(s.peek(5), 99);
  EXPECT_EQ(s.reads(), 3u);
}

TEST(Sram, WritesFromSeveralPortsLandTogether) {
  Clock clock;
  Sram<int> s(clock, "t.s", 8, 8, 2, 2);
  s.write(0, 1);
  s.write(1, 2);
  clock.now += 5;  // landed lazily, however many cycles later the next access comes
  EXPECT_EQ(s.read(0), 1);
  EXPECT_EQ(s.read(1), 2);
}

TEST(Sram, PortAndAddressErrorsNameSramCycleAndNumbers) {
  Clock clock;
  clock.now = 9;
  Sram<int> s(clock, "pipe2.slice", 8, 16, 1, 1);
  s.read(0);
  std::string msg = error_of([&] { s.read(1); });
  EXPECT_PRED2(contains, msg, "pipe2.slice");
  EXPECT_PRED2(contains, msg, "cycle 9");
  EXPECT_PRED2(contains, msg, "exceeds its 1 read port");
  s.write(0, 1);
  msg = error_of([&] { s.write(1, 2); });
  EXPECT_PRED2(contains, msg, "exceeds its 1 write port");
  ++clock.now;
  EXPECT_NO_THROW(s.read(1));  // ports are free again in the next cycle
  msg = error_of([&] { s.write(8, 0); });
  EXPECT_PRED2(contains, msg, "pipe2.slice");
  EXPECT_PRED2(contains, msg, "address 8");
  EXPECT_PRED2(contains, msg, "entries 8");
  Sram<int> two(clock, "t.two", 8, 16, 2, 2);
  two.write(4, 1);
  EXPECT_PRED2(contains, error_of([&] { two.write(4, 2); }), "second write in one cycle to address 4");
}

TEST(Sram, ReadNChecksLikeReadsOneAtATime) {
  Clock clock;
  Sram<int> s(clock, "t.n", 8, 16, 4, 1);
  for (int a = 0; a < 8; ++a) s.preload(size_t(a), 10 + a);
  s.write(2, 99);  // lands next cycle: read_n sees the old value
  const size_t addrs[3] = {2, 5, 7};
  int out[3];
  s.read_n(addrs, out);
  EXPECT_EQ(out[0], 12);
  EXPECT_EQ(out[1], 15);
  EXPECT_EQ(out[2], 17);
  EXPECT_EQ(s.reads(), 3u);
  int one[1];
  s.read_n<1>({0}, one);  // the fourth port
  EXPECT_PRED2(contains, error_of([&] { s.read_n<1>({1}, one); }),
               "read of address 1 at cycle 0 exceeds its 4 read ports");
  ++clock.now;
  s.read(6);
  // Three ports left: the last read of the four fails, as read() would.
  const size_t four[4] = {0, 1, 3, 4};
  int out4[4];
  EXPECT_PRED2(contains, error_of([&] { s.read_n(four, out4); }), "read of address 4 at cycle 1 exceeds its 4");
  ++clock.now;
  const size_t bad[4] = {2, 8, 1, 1};  // the address error comes first
  EXPECT_PRED2(contains, error_of([&] { s.read_n(bad, out4); }), "read address 8 at cycle 2 (entries 8)");
  ++clock.now;
  s.read_n(addrs, out);
  EXPECT_EQ(out[0], 99);
}

TEST(Sram, AnAddressMayBeWrittenAgainInTheNextCycle) {
  // The second-write check belongs to one cycle: the same addresses (spread
  // over the entries) are written again in each of three cycles.
  Clock clock;
  Sram<int> s(clock, "t.again", 130, 16, 1, 3);
  for (int cycle = 0; cycle < 3; ++cycle, ++clock.now) {
    for (size_t a : {size_t(63), size_t(64), size_t(129)}) EXPECT_NO_THROW(s.write(a, cycle + int(a)));
    EXPECT_FALSE(s.try_write(64, 0));  // the three ports are taken: no write, no error
  }
  EXPECT_EQ(s.read(63), 2 + 63);
  EXPECT_EQ(s.writes(), 9u);
}

TEST(Sram, TryWriteWaitsForAPortAndChecksLikeWrite) {
  Clock clock;
  Sram<int> s(clock, "t.try", 8, 16, 1, 2);
  EXPECT_TRUE(s.try_write(0, 1));
  EXPECT_TRUE(s.try_write(1, 2));
  EXPECT_FALSE(s.try_write(2, 3));  // both ports taken: no write, no error
  EXPECT_EQ(s.writes(), 2u);
  EXPECT_EQ(s.read(0), 0);  // read before write, as with write()
  EXPECT_PRED2(contains, error_of([&] { s.write(3, 4); }), "exceeds its 2 write ports");
  ++clock.now;
  EXPECT_EQ(s.read(1), 2);
  EXPECT_EQ(s.peek(2), 0);  // the refused write never lands
  EXPECT_TRUE(s.try_write(2, 3));
  EXPECT_PRED2(contains, error_of([&] { s.try_write(2, 5); }), "second write in one cycle to address 2");
  EXPECT_PRED2(contains, error_of([&] { s.try_write(8, 5); }), "write address 8 at cycle 1 (entries 8)");
  ++clock.now;
  EXPECT_EQ(s.read(2), 3);
}

TEST(Sram, PortsResetEachCycleAfterAnyAccess) {
  Clock clock;
  Sram<int> s(clock, "t.c", 4, 8, 1, 2);
  s.write(0, 1);
  s.write(1, 2);
  ++clock.now;
  EXPECT_EQ(s.peek(0), 1);  // staged in an earlier cycle: visible before anything lands
  s.read(0);  // lands the staged writes and frees the write ports
  s.write(0, 3);
  s.write(1, 4);
  EXPECT_PRED2(contains, error_of([&] { s.write(2, 5); }), "exceeds its 2 write ports");
  EXPECT_EQ(s.peek(1), 2);
  clock.now += 3;
  EXPECT_EQ(s.read(1), 4);
  EXPECT_EQ(s.writes(), 4u);
}

// ---------------------------------------------------------------- BankedSram

TEST(BankedSram, RowReadsSeeTheStartOfTheCycleAndCountOnEveryBank) {
  Clock clock;
  BankedSram<uint16_t> s(clock, "slices", 4, 8, 12, 2, 1);
  EXPECT_TRUE(s.try_write(2, 5, 7));
  EXPECT_FALSE(s.try_write(2, 6, 8));  // bank 2's one port is taken: no write, no error
  EXPECT_TRUE(s.try_write(3, 5, 9));   // bank 3 has its own
  const size_t rows[2] = {5, 0};
  uint16_t out[2][4];
  s.read_rows(rows, out);
  EXPECT_EQ(out[0][2], 0);  // the writes land next cycle
  EXPECT_EQ(s.peek(2, 5), 0);
  ++clock.now;
  EXPECT_EQ(s.peek(2, 5), 7);
  s.read_rows<4, 1>({5}, reinterpret_cast<uint16_t(&)[1][4]>(out[0]));
  EXPECT_EQ(out[0][0], 0);
  EXPECT_EQ(out[0][2], 7);
  EXPECT_EQ(out[0][3], 9);
  EXPECT_EQ(s.reads(), 3u);  // row reads: each read every bank once
  EXPECT_EQ(s.writes(2), 1u);
  EXPECT_EQ(s.writes(3), 1u);
  EXPECT_EQ(s.writes(0), 0u);
  EXPECT_EQ(s.storage_bits(), 4u * 8u * 12u);
  EXPECT_EQ(s.bank_storage_bits(), 8u * 12u);
}

// The same random traffic through a BankedSram and through one Sram per bank
// (a row read as a read of each bank; a buffer of writes drained by
// write_in_order, and by try_write on the Srams until one refuses): the same
// values, refusals and counts.
TEST(BankedSram, BehavesAsOneSramPerBank) {
  constexpr int B = 4;
  Clock clock;
  BankedSram<uint16_t> banked(clock, "b", B, 16, 12, 3, 2);
  std::vector<std::unique_ptr<Sram<uint16_t>>> banks;
  for (int q = 0; q < B; ++q) banks.push_back(std::make_unique<Sram<uint16_t>>(clock, "s", 16, 12, 3, 2));
  struct W {
    unsigned bank;
    size_t addr;
    uint16_t v;
  };
  std::mt19937 rng(7);
  for (; clock.now < 400; clock.now += 1 + rng() % 2) {
    const int reads = int(rng() % 4);  // up to the three ports
    for (int r = 0; r < reads; ++r) {
      const size_t row = rng() % 16;
      uint16_t got[1][B];
      banked.read_rows<B, 1>({row}, got);
      for (int q = 0; q < B; ++q) ASSERT_EQ(got[0][q], banks[size_t(q)]->read(row)) << "cycle " << clock.now;
    }
    // A buffer of writes to distinct entries, drained in order while ports last.
    std::vector<W> buffer;
    for (int n = int(rng() % 10); n > 0; --n) {
      const W w{unsigned(rng() % B), size_t(rng() % 16), uint16_t(rng() % 4096)};
      if (std::none_of(buffer.begin(), buffer.end(), [&](const W& o) { return o.bank == w.bank && o.addr == w.addr; }))
        buffer.push_back(w);
    }
    size_t written = 0;
    const W* stop = banked.write_in_order(buffer.data(), buffer.data() + buffer.size(), [&](const W& w) {
      ASSERT_EQ(&w, &buffer[written]);
      ++written;
    });
    size_t expected = 0;
    while (expected < buffer.size() &&
           banks[buffer[expected].bank]->try_write(buffer[expected].addr, buffer[expected].v))
      ++expected;
    ASSERT_EQ(written, expected) << "cycle " << clock.now;
    ASSERT_EQ(stop, buffer.data() + expected);
  }
  for (int q = 0; q < B; ++q) {
    EXPECT_EQ(banked.writes(unsigned(q)), banks[size_t(q)]->writes());
    EXPECT_EQ(banked.reads(), banks[size_t(q)]->reads());
    for (size_t a = 0; a < 16; ++a) EXPECT_EQ(banked.peek(unsigned(q), a), banks[size_t(q)]->peek(a));
  }
  EXPECT_GT(banked.writes(0), 50u);
}

TEST(BankedSram, ErrorsNameTheBankTheAddressAndTheCycle) {
  Clock clock;
  clock.now = 4;
  BankedSram<uint16_t> s(clock, "slices", 2, 8, 12, 2, 1);
  uint16_t out[2][2];
  const size_t two[2] = {1, 2};
  s.read_rows(two, out);
  EXPECT_PRED2(contains, error_of([&] { s.read_rows<2, 1>({3}, reinterpret_cast<uint16_t(&)[1][2]>(out[0])); }),
               "sram 'slices.bank0': read of address 3 at cycle 4 exceeds its 2 read ports");
  ++clock.now;
  const size_t bad[2] = {1, 8};
  EXPECT_PRED2(contains, error_of([&] { s.read_rows(bad, out); }), "'slices.bank0': read address 8 at cycle 5 (entries 8)");
  ++clock.now;
  const size_t three[3] = {0, 1, 2};  // one more than the ports: the third fails
  uint16_t out3[3][2];
  EXPECT_PRED2(contains, error_of([&] { s.read_rows(three, out3); }), "read of address 2 at cycle 6 exceeds");
  EXPECT_PRED2(contains, error_of([&] { s.try_write(1, 9, 0); }), "'slices.bank1': write address 9 at cycle 6");
  EXPECT_PRED2(contains, error_of([&] { s.try_write(2, 0, 0); }), "'slices bank 2': write address 0");
  struct W {
    unsigned bank;
    size_t addr;
    uint16_t v;
  };
  const W again[2] = {{1, 3, 1}, {1, 3, 2}};
  // With one write port the second is refused (ports are checked first); with two it is an error.
  EXPECT_EQ(s.write_in_order(again, again + 2, [](const W&) {}), again + 1);
  BankedSram<uint16_t> wide(clock, "two", 2, 8, 12, 1, 2);
  EXPECT_PRED2(contains, error_of([&] { wide.write_in_order(again, again + 2, [](const W&) {}); }),
               "'two.bank1': second write in one cycle to address 3 at cycle 6");
  EXPECT_PRED2(contains, error_of([] { Clock c; BankedSram<int> z(c, "z", 17, 1, 1, 1, 1); }), "needs 1 to 16 banks");
}

// ---------------------------------------------------------------- Delay

TEST(Delay, OutputExactlyLatencyCyclesLater) {
  for (unsigned latency : {1u, 2u, 3u, 5u, 8u}) {
    Clock clock;
    Delay<int> d(clock, "t.d", latency);
    std::vector<std::pair<uint64_t, int>> out;
    for (; clock.now < 40; ++clock.now) {
      if (d.has_output()) out.emplace_back(clock.now, d.output());  // before or after
      if (clock.now % 3 != 1 && clock.now < 30) d.push(int(clock.now) * 10);
    }
    std::vector<std::pair<uint64_t, int>> want;
    for (uint64_t t = 0; t < 30; ++t)
      if (t % 3 != 1) want.emplace_back(t + latency, int(t) * 10);
    EXPECT_EQ(out, want) << "latency " << latency;
    EXPECT_EQ(d.in_flight(), 0u);
  }
}

TEST(Delay, PushBeforeOutputInSameCycleDoesNotClobber) {
  Clock clock;
  Delay<int> d(clock, "t.d", 3);
  d.push(1);
  clock.now = 3;
  d.push(2);  // pushed first this time
  ASSERT_TRUE(d.has_output());
  EXPECT_EQ(d.output(), 1);
  EXPECT_EQ(d.in_flight(), 1u);
}

TEST(Delay, ErrorsNameTheDelay) {
  Clock clock;
  Delay<int> d(clock, "pipe0.interp", 2);
  d.push(1);
  EXPECT_PRED2(contains, error_of([&] { d.push(2); }), "pipe0.interp': second push at cycle 0");
  EXPECT_PRED2(contains, error_of([&] { d.output(); }), "pipe0.interp");
}

// ---------------------------------------------------------------- StallInjector

TEST(StallInjector, RateAndDeterminism) {
  StallInjector never(1, 0.0), always(1, 1.0), some(42, 0.25), same(42, 0.25);
  int n = 0;
  for (int i = 0; i < 100000; ++i) {
    EXPECT_FALSE(never.stall());
    EXPECT_TRUE(always.stall());
    const bool s = some.stall();
    EXPECT_EQ(s, same.stall());
    n += s;
  }
  EXPECT_NEAR(n / 100000.0, 0.25, 0.01);
  EXPECT_EQ(some.stalls(), uint64_t(n));
  EXPECT_PRED2(contains, error_of([] { StallInjector bad(1, 1.5); }), "1.5");
}

// ---------------------------------------------------------------- Stats, Registry

TEST(Stats, SnapshotHoldsNamesUnitsDescriptionsValues) {
  Stats stats;
  uint64_t busy = 0;
  stats.add_counter("pipe0.interp.busy", "cycles", "cycles with a sample in flight", &busy);
  stats.add_value("pipe0.interp.utilisation", "fraction", "busy / cycles", [&] { return busy / 10.0; });
  busy = 4;  // counters are read at snapshot time
  const std::vector<Stats::Entry> snap = stats.snapshot();
  ASSERT_EQ(snap.size(), 2u);
  EXPECT_EQ(snap[0].name, "pipe0.interp.busy");
  EXPECT_EQ(snap[0].unit, "cycles");
  EXPECT_EQ(snap[0].description, "cycles with a sample in flight");
  EXPECT_EQ(snap[0].value, 4.0);
  EXPECT_EQ(snap[1].name, "pipe0.interp.utilisation");
  EXPECT_EQ(snap[1].value, 0.4);
  EXPECT_TRUE(stats.contains("pipe0.interp.busy"));
  EXPECT_PRED2(contains, error_of([&] { stats.value("pipe0.nothing"); }), "pipe0.nothing");
}

TEST(Stats, DuplicateAndMalformedNamesAreErrors) {
  Stats stats;
  uint64_t c = 0;
  stats.add_counter("a.b", "count", "", &c);
  EXPECT_PRED2(contains, error_of([&] { stats.add_counter("a.b", "count", "", &c); }), "duplicate name 'a.b'");
  EXPECT_PRED2(contains, error_of([&] { stats.add_value("a.b", "count", "", [] { return 1.0; }); }), "duplicate");
  for (const char* bad : {"", ".a", "a.", "a..b", "a b", "a/b"})
    EXPECT_PRED2(contains, error_of([&] { stats.add_counter(bad, "count", "", &c); }), "bad name") << bad;
  EXPECT_PRED2(contains, error_of([&] { stats.add_counter("x", "", "", &c); }), "no unit");
  EXPECT_PRED2(contains, error_of([&] { stats.add_counter("y", "count", "", nullptr); }), "no storage");
  EXPECT_EQ(stats.size(), 1u);
}

TEST(Registry, AddsComponentCountersAndDumpsState) {
  Clock clock;
  Stats stats;
  Registry reg(stats);
  Fifo<int> f(clock, "pipe0.beam", 4, 12);
  Sram<int> s(clock, "pipe0.slice", 64, 16, 1, 1);
  Delay<int> d(clock, "pipe0.interp", 3);
  reg.add(f);
  reg.add(s);
  reg.add(d);
  reg.add_unit("pipe0.shade", [] { return "idle"; });
  BankedSram<int> banked(clock, "slices", 2, 8, 12, 1, 1);
  reg.add(banked);  // each bank as an Sram of its own
  EXPECT_TRUE(banked.try_write(1, 0, 5));
  EXPECT_EQ(stats.value("slices.bank1.writes"), 1.0);
  EXPECT_EQ(stats.value("slices.bank0.writes"), 0.0);
  EXPECT_EQ(stats.value("slices.bank0.storage_bits"), 96.0);
  EXPECT_PRED2(contains, reg.dump(), "sram  slices.bank1  8 x 12 bits, 0 reads, 1 writes");
  EXPECT_PRED2(contains, error_of([&] { reg.add(f); }), "duplicate component name 'pipe0.beam'");
  f.push(1);
  d.push(2);
  s.write(0, 1);
  EXPECT_EQ(stats.value("pipe0.beam.pushes"), 1.0);
  EXPECT_EQ(stats.value("pipe0.beam.storage_bits"), 48.0);
  EXPECT_EQ(stats.value("pipe0.slice.writes"), 1.0);
  EXPECT_EQ(stats.value("pipe0.slice.storage_bits"), 1024.0);
  EXPECT_EQ(stats.value("pipe0.interp.pushes"), 1.0);
  const std::string dump = reg.dump();
  EXPECT_PRED2(contains, dump, "fifo  pipe0.beam");
  EXPECT_PRED2(contains, dump, "1/4 entries, front pushed this cycle");
  EXPECT_PRED2(contains, dump, "64 x 16 bits");
  EXPECT_PRED2(contains, dump, "1 in flight, latency 3");
  EXPECT_PRED2(contains, dump, "pipe0.shade");
}

// ZeroedArray: every element starts at zero, small arrays come from the heap,
// large ones in whole huge pages of their own; moves hand the block over.
TEST(ZeroedArray, StartsZeroLargeBlocksAlignedToHugePages) {
  constexpr size_t kHuge = ZeroedArray<int>::kHugePage;
  ZeroedArray<uint16_t> small(100);
  EXPECT_FALSE(small.huge());
  EXPECT_EQ(std::count(small.data(), small.data() + small.size(), 0), 100);
  ZeroedArray<int> large(kHuge / sizeof(int) + 3);  // a little over one huge page
  ASSERT_TRUE(large.huge());
  EXPECT_EQ(reinterpret_cast<uintptr_t>(large.data()) % kHuge, 0u);
  EXPECT_EQ(std::count(large.data(), large.data() + large.size(), 0), std::ptrdiff_t(large.size()));
  large[large.size() - 1] = 5;
  large[0] = -1;
  ZeroedArray<int> moved = std::move(large);
  EXPECT_EQ(large.size(), 0u);
  EXPECT_EQ(large.data(), nullptr);
  EXPECT_EQ(moved[0], -1);
  EXPECT_EQ(moved[moved.size() - 1], 5);
  moved = ZeroedArray<int>(10);  // the huge block is unmapped, a small one takes its place
  EXPECT_EQ(std::count(moved.data(), moved.data() + moved.size(), 0), 10);
  EXPECT_THROW(ZeroedArray<int>(~size_t(0) / 2), std::bad_array_new_length);
}

}  // namespace
}  // namespace vpsim::sim
