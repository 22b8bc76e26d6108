// A miniature model in the intended style: a producer, six stages and a consumer
// joined by seven FIFOs. Each unit is a plain struct with tick(); the model's step()
// calls them directly (no virtual calls, no commit pass) and then advances the clock.
// Used by tests/sim_test.cpp and tools/bench/sim_bench.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "sim/clock.h"
#include "sim/fifo.h"
#include "sim/registry.h"
#include "sim/stall.h"
#include "sim/stats.h"
#include "sim/watchdog.h"

namespace vpsim::sim::example {

using Word = uint32_t;

// Stage k computes v * 3 + k, so a wrong path through the chain shows in the value.
inline Word stage_fn(Word v, unsigned k) { return v * 3u + k; }

struct Producer {
  Fifo<Word>* out = nullptr;
  Word count = 0;  // values 0 .. count-1
  StallInjector* stall = nullptr;
  uint64_t sent = 0;

  void tick() {
    if (stall && stall->stall()) return;
    if (sent < count && out->can_push()) out->push(Word(sent++));
  }
};

struct Stage {
  Fifo<Word>* in = nullptr;
  Fifo<Word>* out = nullptr;
  unsigned index = 0;
  StallInjector* stall = nullptr;
  uint64_t busy = 0;  // cycles in which a value moved

  void tick() {
    if (stall && stall->stall()) return;
    if (in->can_pop() && out->can_push()) {
      out->push(stage_fn(in->pop(), index));
      ++busy;
    }
  }
  std::string describe() const {
    return std::string(in->can_pop() ? "input ready" : "waiting for input") + ", " +
           (out->can_push() ? "output has space" : "waiting for output space") + ", busy " + std::to_string(busy);
  }
};

struct Consumer {
  Fifo<Word>* in = nullptr;
  Watchdog* watchdog = nullptr;
  StallInjector* stall = nullptr;
  std::vector<Word>* record = nullptr;  // optional; reserve it: no allocation per cycle
  uint64_t received = 0;
  uint64_t checksum = 0;

  void tick() {
    if (stall && stall->stall()) return;
    if (!in->can_pop()) return;
    const Word v = in->pop();
    checksum = checksum * 1000003u + v;
    if (record) record->push_back(v);
    ++received;
    watchdog->progress();
  }
};

class Chain {
 public:
  static constexpr unsigned kStages = 6;
  struct Config {
    size_t fifo_depth = 4;
    Word items = 1000;
    double stall_rate = 0.0;  // 0: no injectors at all
    uint64_t seed = 1;
    uint64_t watchdog_limit = 1000;
  };

  explicit Chain(const Config& c) : config(c), registry(stats), watchdog(clock, c.watchdog_limit, &registry) {
    for (unsigned i = 0; i <= kStages; ++i) {
      queues.emplace_back(clock, "chain.q" + std::to_string(i), c.fifo_depth, 32);
      registry.add(queues.back());
    }
    // One injector per unit, so their random streams do not depend on evaluation order.
    auto injector = [&](unsigned unit) -> StallInjector* {
      if (c.stall_rate == 0.0) return nullptr;
      return &stalls.emplace_back(c.seed * 64 + unit, c.stall_rate);
    };
    producer = Producer{&queues[0], c.items, injector(0)};
    for (unsigned k = 0; k < kStages; ++k) stages[k] = Stage{&queues[k], &queues[k + 1], k, injector(k + 1)};
    consumer = Consumer{&queues[kStages], &watchdog, injector(kStages + 1)};

    registry.add_unit("chain.producer", [this] { return "sent " + std::to_string(producer.sent); });
    stats.add_counter("chain.producer.sent", "values", "values pushed into q0", &producer.sent);
    for (unsigned k = 0; k < kStages; ++k) {
      const std::string name = "chain.s" + std::to_string(k);
      registry.add_unit(name, [this, k] { return stages[k].describe(); });
      stats.add_counter(name + ".busy", "cycles", "cycles in which the stage moved a value", &stages[k].busy);
    }
    registry.add_unit("chain.consumer", [this] {
      return "received " + std::to_string(consumer.received) + "/" + std::to_string(config.items);
    });
    stats.add_counter("chain.consumer.received", "values", "values taken from q6", &consumer.received);
    stats.add_counter("chain.cycles", "cycles", "simulated cycles", &clock.now);
  }
  Chain(const Chain&) = delete;
  Chain& operator=(const Chain&) = delete;

  // One cycle. Consumers first is the usual order; producers first must give the
  // same result, which is what the FIFO rules guarantee.
  template <bool kBackToFront = true>
  void step() {
    if constexpr (kBackToFront) {
      consumer.tick();
      for (unsigned k = kStages; k-- > 0;) stages[k].tick();
      producer.tick();
    } else {
      producer.tick();
      for (unsigned k = 0; k < kStages; ++k) stages[k].tick();
      consumer.tick();
    }
    watchdog.check();
    ++clock.now;
  }

  // Until the consumer has every value; returns the number of cycles.
  template <bool kBackToFront = true>
  uint64_t run() {
    while (consumer.received < config.items) step<kBackToFront>();
    return clock.now;
  }

  Config config;
  Clock clock;
  Stats stats;
  Registry registry;
  Watchdog watchdog;
  std::deque<Fifo<Word>> queues;     // q0: producer -> s0, ..., q6: s5 -> consumer
  std::deque<StallInjector> stalls;  // stable addresses
  Producer producer;
  std::array<Stage, kStages> stages;
  Consumer consumer;
};

}  // namespace vpsim::sim::example
