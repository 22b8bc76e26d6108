// StallInjector: random stalls for testing timing independence. A unit that owns one
// asks stall() once per cycle and skips the cycle when it says so: timing changes,
// data must not. Deterministic for a seed and independent of evaluation order as long
// as each unit has its own injector (a shared one would hand out its random numbers
// in evaluation order). splitmix64: tiny, fast, and the same on every platform, which
// std:: distributions are not.
#pragma once

#include <cstdint>
#include <string>

#include "sim/error.h"

namespace vpsim::sim {

class StallInjector {
 public:
  // rate: probability of a stall per call, in [0, 1].
  StallInjector(uint64_t seed, double rate) : state_(seed) {
    if (!(rate >= 0.0 && rate <= 1.0))
      throw SimError("stall injector: rate " + std::to_string(rate) + " is not in [0, 1]");
    threshold_ = uint64_t(rate * double(uint64_t(1) << 53));  // exact: compare 53 random bits
  }

  bool stall() {
    const bool s = (next() >> 11) < threshold_;
    stalls_ += s;
    return s;
  }
  uint64_t stalls() const { return stalls_; }

 private:
  uint64_t next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    return z ^ (z >> 31);
  }

  uint64_t state_;
  uint64_t threshold_ = 0;
  uint64_t stalls_ = 0;
};

}  // namespace vpsim::sim
