// Fifo<T>: a bounded hardware FIFO with register semantics and no commit phase.
//
// Rules (docs/sim.md), for one producer unit and one consumer unit per FIFO:
// - An entry pushed in cycle t is visible to the consumer from cycle t+L on, L the
//   FIFO's latency (>= 1, default 1: a pipelined producer of L stages).
// - Space: a push in cycle t needs (occupancy at the start of t) + (pushes in t) <
//   capacity. A pop in cycle t frees its slot only in t+1.
// Together these make every result independent of the order in which the units of
// a cycle are evaluated. Consequence: one push and one pop per cycle need capacity
// >= 2; with capacity 1 the slot is busy for two cycles and throughput halves.
//
// How: every slot of the ring carries `ready`, the first cycle in which its content
// may be used: an entry from L cycles after its push, a free slot from the cycle
// after its pop. A full slot also has bit 63 set, so can_push() and can_pop() each
// read a single slot (tail or head) and no occupancy count; nothing runs between
// cycles and there is no per-cycle bookkeeping.
//
// Not copyable or movable: Registry and Stats keep pointers into it. Keep FIFOs as
// named members, or in a std::deque / behind std::unique_ptr.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "sim/clock.h"
#include "sim/error.h"

namespace vpsim::sim {

template <class T>
class Fifo {
 public:
  Fifo(const Clock& clock, std::string name, size_t capacity, unsigned bits_per_entry, unsigned latency = 1)
      : clock_(&clock), name_(std::move(name)), capacity_(uint32_t(capacity)), latency_(latency),
        full_after_(kFull + latency), storage_bits_(uint64_t(capacity) * bits_per_entry), ring_(capacity) {
    clock.parts.push_back({"fifo", name_});
    if (capacity == 0 || capacity > (size_t(1) << 31))
      throw SimError("fifo '" + name_ + "': capacity " + std::to_string(capacity) + " is not in [1, 2^31]");
    if (latency == 0 || latency > (1u << 30))
      throw SimError("fifo '" + name_ + "': latency " + std::to_string(latency) + " is not in [1, 2^30]");
    first_ = head_ = tail_ = ring_.data();
    end_ = first_ + capacity;
    probe_ = end_ - 1;  // peak 0
  }
  Fifo(const Fifo&) = delete;
  Fifo& operator=(const Fifo&) = delete;

  // ---- consumer side
  // A free slot's `ready - kFull` wraps past any cycle, so only entries pass.
  bool can_pop() const { return head_->ready - kFull <= clock_->now; }
  const T& front() const {
    if (!can_pop()) fail_empty("front");
    return head_->value;
  }
  [[nodiscard]] T pop() {
    T v = std::move(head_->value);
    drop();
    return v;
  }
  // pop() for an entry the consumer has already read through front(): no copy
  // of it (groups of the pipelines are hundreds of bytes).
  void drop() {
    if (!can_pop()) fail_empty("pop");
    release_head();
  }
  // The test and the read in one: the head entry if it is visible this cycle,
  // else null. Then drop(seen) pops it without a second visibility test.
  const T* visible() const { return can_pop() ? &head_->value : nullptr; }
  // drop() of `seen`, an entry visible() or front() returned in this tick. It was
  // visible then and stays so; the check is that it is still the head, so a
  // second drop of it, or a stale entry, fails (and that the head slot is full:
  // in a ring of one slot the head after a drop is the same slot). Both tests
  // read only the head slot, which the unit has just read.
  void drop(const T& seen) {
    if (&seen != &head_->value || head_->ready < kFull) [[unlikely]]
      fail_not_head();
    release_head();
  }

  // ---- producer side
  // A full slot's `ready` has bit 63 set and exceeds any cycle.
  bool can_push() const { return tail_->ready <= clock_->now; }
  // Free slots this cycle: capacity - (occupancy at cycle start + pushes this cycle).
  size_t space() const { return capacity_ - used(); }
  // By reference: an entry is copied once, into its slot.
  void push(const T& v) { place() = v; }
  void push(T&& v) { place() = std::move(v); }
  // A push whose entry the producer writes in place, with no copy through a
  // buffer of its own: the slot still holds an old entry, so the producer writes
  // every field, within its tick (the entry is visible from a later cycle).
  [[nodiscard]] T& push_slot() { return place(); }
  // The test and the push in one: push_slot() if there is space this cycle, else
  // null and no push.
  [[nodiscard]] T* try_push_slot() { return can_push() ? &claim() : nullptr; }

 private:
  // Claims the tail slot for a push and returns where its value goes.
  T& place() {
    if (!can_push()) fail_full();
    return claim();
  }
  // place() once can_push() holds.
  T& claim() {
    Slot& s = *tail_;
    s.ready = clock_->now + full_after_;  // full, visible L cycles on
    tail_ = next(tail_);
    ++pushes_;
    if (probe_) track_peak();
    return s.value;
  }
  // Free slots ready for a push are a prefix of the ring from the tail (pops go in
  // ring order; full slots follow). More than peak_ slots are in use iff probe_, the
  // slot C - peak_ - 1 after the tail, is not among them: it moves with the tail, so
  // a push costs one step and one load; used() only when the peak grows, at most C
  // times. At peak C nothing is tracked any more: probe_ is null.
  void track_peak() {
    probe_ = next(probe_);
    if (probe_->ready > clock_->now) [[unlikely]]
      grow_peak();
  }
  // Out of line: at most C calls, and inlined, its loop would take registers at
  // every push site.
  [[gnu::noinline]] void grow_peak() {
    peak_ = used();
    probe_ = peak_ < capacity_ ? slot_after(tail_, capacity_ - 1 - size_t(peak_)) : nullptr;
  }

 public:
  // Entries held now. Between cycles (after every unit ran, before ++now) this is
  // the end-of-cycle occupancy, independent of evaluation order: sample it there.
  size_t size() const { return size_t(pushes_ - pops_); }
  bool empty() const { return pushes_ == pops_; }

  // For traces and dumps (uncounted, no visibility rule): the oldest entry held,
  // visible or not; and the n-th entry ever pushed (0-based) while its slot still
  // holds it. Entry n lives in slot n mod capacity until push n + capacity; a
  // popped entry stays readable at least until the end of the cycle of its pop
  // (the space rule), for trivially copyable T, whose value a pop leaves as it is.
  const T* peek() const { return empty() ? nullptr : &head_->value; }
  const T* entry(uint64_t n) const
    requires std::is_trivially_copyable_v<T>
  {
    return n < pushes_ && n + capacity_ >= pushes_ ? &ring_[size_t(n % capacity_)].value : nullptr;
  }

  const std::string& name() const { return name_; }
  size_t capacity() const { return capacity_; }
  unsigned latency() const { return latency_; }
  uint64_t storage_bits() const { return storage_bits_; }
  // Counters; stable addresses, read by Stats at snapshot time.
  const uint64_t& pushes() const { return pushes_; }
  const uint64_t& pops() const { return pops_; }
  // Most slots in use in any cycle (held at its start + pushed during it).
  const uint64_t& peak_occupancy() const { return peak_; }

  // One line for dumps: "3/4 entries, front visible".
  std::string describe() const {
    std::string s = std::to_string(size()) + "/" + std::to_string(capacity_) + " entries";
    if (!empty()) s += can_pop() ? ", front visible" : latency_ == 1 ? ", front pushed this cycle" : ", front not yet visible";
    return s;
  }

 private:
  static constexpr uint64_t kFull = uint64_t(1) << 63;
  struct Slot {
    T value{};
    uint64_t ready = 0;  // free since before cycle 0
  };

  // Slot pointers rather than indices: no multiply by the slot size per access.
  // Both ends read first, so that the wrap is a select, not a branch: a branch
  // that goes the other way once a lap is mispredicted once a lap.
  Slot* next(Slot* s) const {
    Slot* const first = first_;
    ++s;
    return s == end_ ? first : s;
  }
  Slot* slot_after(Slot* s, size_t k) const {  // k < capacity
    size_t j = size_t(s - first_) + k;
    return first_ + (j >= capacity_ ? j - capacity_ : j);
  }
  // Slots in use this cycle: entries held + slots popped this cycle. The latter are
  // the free slots just before the head that are ready next cycle (pops go in ring
  // order), so this reads one slot per pop of this cycle, usually 0 or 1.
  size_t used() const {
    const uint64_t popped_now = clock_->now + 1;
    size_t u = size();
    for (const Slot* s = head_; u < capacity_; ++u) {
      s = (s == first_ ? end_ : s) - 1;
      if (s->ready != popped_now) break;
    }
    return u;
  }

  [[noreturn, gnu::cold, gnu::noinline]] void fail_full() const {
    const size_t popped = used() - size();
    throw SimError("fifo '" + name_ + "': push into a full fifo at cycle " + std::to_string(clock_->now) +
                   " (occupancy " + std::to_string(size()) + "/" + std::to_string(capacity_) +
                   (popped ? ", " + std::to_string(popped) + " popped this cycle: free next cycle)" : ")"));
  }
  void release_head() {
    head_->ready = clock_->now + 1;  // free from the next cycle on
    head_ = next(head_);
    ++pops_;
  }

  [[noreturn, gnu::cold, gnu::noinline]] void fail_not_head() const {
    throw SimError("fifo '" + name_ + "': drop of an entry that is not the head at cycle " +
                   std::to_string(clock_->now) + " (occupancy " + std::to_string(size()) + "/" +
                   std::to_string(capacity_) + ": dropped already?)");
  }
  [[noreturn, gnu::cold, gnu::noinline]] void fail_empty(const char* op) const {
    throw SimError("fifo '" + name_ + "': " + op + " with no visible entry at cycle " +
                   std::to_string(clock_->now) + " (occupancy " + std::to_string(size()) + "/" +
                   std::to_string(capacity_) +
                   (empty()           ? ")"
                    : latency_ == 1 ? ", entries pushed this cycle are visible next cycle)"
                                    : ", entries are visible " + std::to_string(latency_) + " cycles after their push)"));
  }

  const Clock* clock_;
  std::string name_;
  uint32_t capacity_;
  unsigned latency_;  // cycles from a push to the entry's visibility
  uint64_t full_after_;  // kFull + latency_: cycles stay far below 2^63, so no carry
  uint64_t storage_bits_;
  std::vector<Slot> ring_;
  Slot* first_;  // ring_.data(): fixed, the ring never resizes
  Slot* end_;
  Slot* head_;  // oldest entry
  Slot* tail_;  // next slot to fill
  Slot* probe_;  // C - peak_ - 1 slots after the tail, null at peak C (see track_peak)
  uint64_t pushes_ = 0, pops_ = 0, peak_ = 0;
};

}  // namespace vpsim::sim
