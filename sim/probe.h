// ProbeSet: the signals a waveform trace can show. Each is registered once with
// a dotted name ("interp.lerp_i.busy": the segments before the last are its
// scopes), a width in bits and a getter. Nothing is sampled unless a tracer is
// attached; then a ProbeSampler reads the selected probes once per cycle,
// between cycles (after every unit ran, before ++now), where every FIFO and
// counter holds its end-of-cycle value whatever the evaluation order.
//
// Two kinds: a level is what the getter returns now (an occupancy, a row
// address); an increase is how much a monotone counter grew in the cycle (the
// unit's busy counter: 1 in a cycle it worked), so units need no extra state
// for traces: their existing counters say what happened. A total is a level
// that is a monotone counter's value so far (rays finished). Increases and
// totals are counters: each is named as its stat (docs/traces.md, "Names").
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "sim/error.h"

namespace vpsim::sim {

struct Probe {
  enum class Kind { Level, Increase, Total };
  std::string name;
  unsigned width = 1;      // bits, 1 .. 64
  bool is_signed = false;  // two's complement of `width` bits (a beam index can be -1)
  Kind kind = Kind::Level;
  std::string description;
  std::function<uint64_t()> read;  // Level, Total: the value; Increase: the counter's total
  double rate = 0.1;  // expected changes per cycle: a hint for trace-size estimates only
};

// Bits needed to hold 0 .. max, and -1 .. max in two's complement.
inline unsigned bits_for(uint64_t max) {
  unsigned b = 1;
  while (b < 64 && (max >> b) != 0) ++b;
  return b;
}
inline unsigned signed_bits_for(uint64_t max) { return bits_for(max) + 1; }

class ProbeSet {
 public:
  // `rate`: how often the value is expected to change, per cycle (size estimates only).
  void add_level(std::string name, unsigned width, std::string description, std::function<uint64_t()> read,
                 double rate = 0.1) {
    add({std::move(name), width, false, Probe::Kind::Level, std::move(description), std::move(read), rate});
  }
  // A signed level: the getter's int64 in two's complement of `width` bits.
  void add_signed(std::string name, unsigned width, std::string description, std::function<int64_t()> read,
                  double rate = 0.1) {
    add({std::move(name), width, true, Probe::Kind::Level, std::move(description),
         [r = std::move(read)] { return uint64_t(r()); }, rate});
  }
  // A counter shown as its total so far (sampled as a level).
  void add_total(std::string name, unsigned width, std::string description, std::function<uint64_t()> total,
                 double rate = 0.1) {
    add({std::move(name), width, false, Probe::Kind::Total, std::move(description), std::move(total), rate});
  }
  void add_increase(std::string name, unsigned width, std::string description, std::function<uint64_t()> total,
                    double rate = 0.1) {
    add({std::move(name), width, false, Probe::Kind::Increase, std::move(description), std::move(total), rate});
  }

  const std::vector<Probe>& probes() const { return probes_; }
  size_t size() const { return probes_.size(); }

 private:
  void add(Probe p) {
    if (p.width < 1 || p.width > 64) throw SimError("probe '" + p.name + "': width must be 1..64");
    for (const Probe& q : probes_)
      if (q.name == p.name) throw SimError("probe '" + p.name + "' registered twice");
    probes_.push_back(std::move(p));
  }
  std::vector<Probe> probes_;
};

// Reads a selection of probes, one cycle at a time. start() takes the counters'
// totals as the baseline (call it at the end of the cycle before the first
// sample, or before cycle 0); each sample() then gives every selected probe's
// value in the cycle just ended, checked against its width.
class ProbeSampler {
 public:
  ProbeSampler(const ProbeSet& set, std::vector<size_t> selected)
      : set_(&set), selected_(std::move(selected)), values_(selected_.size()), totals_(selected_.size()) {}

  void start() {
    for (size_t k = 0; k < selected_.size(); ++k) {
      const Probe& p = probe(k);
      if (p.kind == Probe::Kind::Increase) totals_[k] = p.read();
    }
  }
  const std::vector<uint64_t>& sample() {
    for (size_t k = 0; k < selected_.size(); ++k) {
      const Probe& p = probe(k);
      uint64_t v = p.read();
      if (p.kind == Probe::Kind::Increase) std::swap(v, totals_[k]), v = totals_[k] - v;
      if (p.width < 64) {
        const uint64_t mask = (uint64_t(1) << p.width) - 1;
        if (p.is_signed) {
          const int64_t s = int64_t(v), lo = -(int64_t(1) << (p.width - 1));
          if (s < lo || s > -lo - 1) fail(p, v);
          v &= mask;
        } else if (v > mask) {
          fail(p, v);
        }
      }
      values_[k] = v;
    }
    return values_;
  }
  const Probe& probe(size_t k) const { return set_->probes()[selected_[k]]; }
  size_t size() const { return selected_.size(); }

 private:
  [[noreturn, gnu::cold]] static void fail(const Probe& p, uint64_t v) {
    throw SimError("probe '" + p.name + "': value " + std::to_string(v) + " does not fit its " +
                   std::to_string(p.width) + " bits");
  }
  const ProbeSet* set_;
  std::vector<size_t> selected_;
  std::vector<uint64_t> values_, totals_;
};

}  // namespace vpsim::sim
