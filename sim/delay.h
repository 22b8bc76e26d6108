// Delay<T>: a fixed-latency pipeline (the depth of a stage). A value pushed in cycle
// t is the output in cycle t + latency, and only then: a pipeline without stalls
// drops what its consumer does not take (put a Fifo behind it to stall).
//
// At most one push per cycle. The ring has more than `latency` slots, so the push of
// cycle t and the output of cycle t (pushed in t - latency) never share a slot: the
// result does not depend on which of the two the model does first. Latency >= 1;
// a zero-latency stage is combinational and belongs inside its unit's tick().
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "sim/clock.h"
#include "sim/error.h"

namespace vpsim::sim {

template <class T>
class Delay {
 public:
  Delay(const Clock& clock, std::string name, unsigned latency)
      : clock_(&clock), name_(std::move(name)), latency_(latency),
        ring_(std::bit_ceil(size_t(latency) + 1)), mask_(ring_.size() - 1) {
    clock.parts.push_back({"delay", name_});
    if (latency == 0) throw SimError("delay '" + name_ + "': latency must be at least 1");
  }
  Delay(const Delay&) = delete;
  Delay& operator=(const Delay&) = delete;

  void push(T v) {
    const uint64_t now = clock_->now;
    Slot& s = ring_[now & mask_];
    if (s.stamp == now) fail("second push");
    s = Slot{std::move(v), now};
    ++pushes_;
  }
  // Something pushed exactly `latency` cycles ago leaves now.
  bool has_output() const {
    const uint64_t now = clock_->now;
    return now >= latency_ && ring_[(now - latency_) & mask_].stamp == now - latency_;
  }
  const T& output() const {
    if (!has_output()) fail("output with nothing leaving");
    return ring_[(clock_->now - latency_) & mask_].value;
  }

  // Values pushed and not yet at the output (cold: for dumps).
  size_t in_flight() const {
    const uint64_t now = clock_->now;
    size_t n = 0;
    for (const Slot& s : ring_)
      if (s.stamp != kNever && s.stamp <= now && s.stamp + latency_ > now) ++n;
    return n;
  }

  const std::string& name() const { return name_; }
  unsigned latency() const { return latency_; }
  const uint64_t& pushes() const { return pushes_; }
  std::string describe() const {
    return std::to_string(in_flight()) + " in flight, latency " + std::to_string(latency_);
  }

 private:
  static constexpr uint64_t kNever = UINT64_MAX;
  struct Slot {
    T value{};
    uint64_t stamp = kNever;
  };

  [[noreturn, gnu::cold, gnu::noinline]] void fail(const char* what) const {
    throw SimError("delay '" + name_ + "': " + what + " at cycle " + std::to_string(clock_->now) +
                   " (latency " + std::to_string(latency_) + ")");
  }

  const Clock* clock_;
  std::string name_;
  unsigned latency_;
  std::vector<Slot> ring_;
  size_t mask_;
  uint64_t pushes_ = 0;
};

}  // namespace vpsim::sim
