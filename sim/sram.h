// Sram<T>: an on-chip memory with a fixed number of read and write ports per cycle.
//
// Rules (docs/sim.md):
// - read(addr) in cycle t returns the value as of the start of t: a write in t is
//   staged and lands in t+1, whatever order the units of t run in. The staging list
//   holds at most write_ports entries and is applied lazily by the first access in a
//   later cycle, so nothing runs between cycles; that access also resets the port
//   counts, so every other access costs one compare of the cycle. Each entry
//   keeps the cycle it was last staged in, so the check for a second write to it
//   is one compare, however many write ports there are.
// - More than read_ports reads or write_ports writes in one cycle (try_write returns
//   false instead), two writes to one address in one cycle, or an address >= entries:
//   SimError.
// Separate read and write ports (a two-port SRAM); a shared read/write port is not
// modelled. Not copyable or movable: Registry and Stats keep pointers into it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "sim/clock.h"
#include "sim/error.h"

namespace vpsim::sim {

template <class T>
class Sram {
 public:
  Sram(const Clock& clock, std::string name, size_t entries, unsigned bits_per_entry, unsigned read_ports,
       unsigned write_ports)
      : clock_(&clock), name_(std::move(name)), entries_(entries), bits_per_entry_(bits_per_entry),
        read_ports_(read_ports), write_ports_(write_ports), storage_bits_(uint64_t(entries) * bits_per_entry),
        data_(entries), staged_at_(entries, UINT64_MAX), staged_(write_ports) {
    clock.parts.push_back({"sram", name_});
    if (entries == 0 || read_ports == 0)
      throw SimError("sram '" + name_ + "': needs at least one entry and one read port");
  }
  Sram(const Sram&) = delete;
  Sram& operator=(const Sram&) = delete;

  T read(size_t addr) {
    sync();
    if (reads_now_ == read_ports_) fail_ports("read", addr, read_ports_);
    if (addr >= entries_) fail_address("read", addr);
    ++reads_now_;
    ++reads_;
    return data_[addr];
  }

  // N reads at once, addrs[r] into out[r]: the same checks and errors as N
  // read() calls, one port compare for all of them.
  template <int N>
  void read_n(const size_t (&addrs)[N], T (&out)[N]) {
    sync();
    bool ok = reads_now_ + N <= read_ports_;
    for (int r = 0; r < N; ++r) ok &= addrs[r] < entries_;
    if (!ok) [[unlikely]] {  // one at a time, to fail where those reads would
      for (int r = 0; r < N; ++r) out[r] = read(addrs[r]);
      return;
    }
    reads_now_ += N;
    reads_ += N;
    for (int r = 0; r < N; ++r) out[r] = data_[addrs[r]];
  }

  void write(size_t addr, T value) {
    sync();
    if (staged_count_ == write_ports_) fail_ports("write", addr, write_ports_);
    stage(addr, std::move(value));
  }
  // write() if a write port is free this cycle, else false (and no write): for a
  // unit that holds a write until its SRAM has a port, such as a de-skew buffer.
  // The same address errors as write().
  bool try_write(size_t addr, T value) {
    sync();
    if (staged_count_ == write_ports_) return false;
    stage(addr, std::move(value));
    return true;
  }

  // Debug and set-up access, no ports, not counted. peek: the value a read would
  // return this cycle. preload: lands at once (table loads before a frame starts).
  T peek(size_t addr) const {
    if (addr >= entries_) fail_address("peek", addr);
    if (cycle_ != clock_->now)
      for (unsigned i = 0; i < staged_count_; ++i)
        if (staged_[i].addr == addr) return staged_[i].value;
    return data_[addr];
  }
  void preload(size_t addr, T value) {
    sync();
    if (addr >= entries_) fail_address("preload", addr);
    data_[addr] = std::move(value);
  }

  const std::string& name() const { return name_; }
  size_t entries() const { return entries_; }
  unsigned bits_per_entry() const { return bits_per_entry_; }
  unsigned read_ports() const { return read_ports_; }
  unsigned write_ports() const { return write_ports_; }
  const uint64_t& storage_bits() const { return storage_bits_; }
  const uint64_t& reads() const { return reads_; }
  const uint64_t& writes() const { return writes_; }

  std::string describe() const {
    return std::to_string(entries_) + " x " + std::to_string(bits_per_entry_) + " bits, " +
           std::to_string(reads_) + " reads, " + std::to_string(writes_) + " writes";
  }

 private:
  // The first access of a cycle: writes staged in an earlier one land (the clock
  // only moves forward) and the port counts start again. One compare per access.
  void sync() {
    if (cycle_ != clock_->now) [[unlikely]]
      new_cycle();
  }
  [[gnu::noinline]] void new_cycle() {
    for (unsigned i = 0; i < staged_count_; ++i) data_[staged_[i].addr] = std::move(staged_[i].value);
    staged_count_ = 0;
    reads_now_ = 0;
    cycle_ = clock_->now;
  }

  // A write with a port: checked, staged for the next cycle, counted.
  void stage(size_t addr, T value) {
    if (addr >= entries_) fail_address("write", addr);
    if (staged_at_[addr] == cycle_) fail_address("second write in one cycle to", addr);
    staged_at_[addr] = cycle_;
    staged_[staged_count_++] = {addr, std::move(value)};
    ++writes_;
  }

  [[noreturn, gnu::cold, gnu::noinline]] void fail_ports(const char* op, size_t addr, unsigned ports) const {
    throw SimError("sram '" + name_ + "': " + op + " of address " + std::to_string(addr) + " at cycle " +
                   std::to_string(clock_->now) + " exceeds its " + std::to_string(ports) + " " + op + " port" +
                   (ports == 1 ? "" : "s"));
  }
  [[noreturn, gnu::cold, gnu::noinline]] void fail_address(const char* op, size_t addr) const {
    throw SimError("sram '" + name_ + "': " + op + " address " + std::to_string(addr) + " at cycle " +
                   std::to_string(clock_->now) + " (entries " + std::to_string(entries_) + ")");
  }

  const Clock* clock_;
  std::string name_;
  size_t entries_;
  unsigned bits_per_entry_, read_ports_, write_ports_;
  uint64_t storage_bits_;
  std::vector<T> data_;
  uint64_t cycle_ = UINT64_MAX;  // of the last access: the staged writes and reads_now_ belong to it
  std::vector<uint64_t> staged_at_;  // per entry: the cycle of its last staged write (UINT64_MAX: none)
  struct Staged {
    size_t addr;
    T value;
  };
  std::vector<Staged> staged_;  // this cycle's writes: staged_count_ of write_ports slots
  unsigned staged_count_ = 0;
  unsigned reads_now_ = 0;
  uint64_t reads_ = 0, writes_ = 0;
};

}  // namespace vpsim::sim
