// BankedSram<T>: B banks of `entries` entries side by side, one per pipeline,
// as the slice memories are. A row read reads entry `row` of every bank at
// once: P pipelines reading one column group read their banks at one address
// in the same cycle, so the banks' read ports move in lockstep and one check
// covers them all. A write goes to one bank, through that bank's own ports.
//
// Rules: Sram's (sim/sram.h), per bank. A read in cycle t returns the state
// at the start of t; writes are staged and land in t+1. More than read_ports
// row reads in a cycle, more than write_ports writes to one bank (try_write
// returns false instead), two writes to one entry in a cycle, or an address
// >= entries: SimError naming the bank ("<name>.bank<q>"), the address and the
// cycle, as the bank's own Sram would.
//
// Storage is row-major, bank fastest, so a row read is one contiguous copy of
// B entries. Not copyable or movable: Registry and Stats keep pointers into it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "sim/clock.h"
#include "sim/error.h"

namespace vpsim::sim {

template <class T>
class BankedSram {
  static_assert(std::is_trivially_copyable_v<T>, "a row read copies B entries at once");

 public:
  static constexpr unsigned kMaxBanks = 16;  // the chip's largest pipeline count
  BankedSram(const Clock& clock, std::string name, unsigned banks, size_t entries, unsigned bits_per_entry,
             unsigned read_ports, unsigned write_ports)
      : clock_(&clock), name_(std::move(name)), banks_(banks), entries_(entries), bits_per_entry_(bits_per_entry),
        read_ports_(read_ports), write_ports_(write_ports), bank_storage_bits_(uint64_t(entries) * bits_per_entry),
        data_(size_t(banks) * entries), staged_at_(size_t(banks) * entries, UINT64_MAX),
        staged_(size_t(banks) * write_ports) {
    if (banks == 0 || banks > kMaxBanks || entries == 0 || read_ports == 0)
      throw SimError("sram '" + name_ + "': needs 1 to " + std::to_string(kMaxBanks) +
                     " banks, at least one entry and one read port");
    for (unsigned q = 0; q < banks; ++q) clock.parts.push_back({"sram", bank_name(q)});
  }
  BankedSram(const BankedSram&) = delete;
  BankedSram& operator=(const BankedSram&) = delete;

  // N row reads: out[r][q] = entry rows[r] of bank q. B must be banks().
  // Counts and fails as N reads of every bank, bank 0 first, would.
  template <int B, int N>
  void read_rows(const size_t (&rows)[N], T (&out)[N][B]) {
    sync();
    bool ok = unsigned(B) == banks_ && reads_now_ + N <= read_ports_;
    for (int r = 0; r < N; ++r) ok &= rows[r] < entries_;
    if (!ok) [[unlikely]]
      fail_rows(rows, N, B);
    reads_now_ += N;
    reads_ += N;
    for (int r = 0; r < N; ++r) std::memcpy(out[r], &data_[rows[r] * B], sizeof out[r]);
  }

  // A write to one bank if it has a write port left this cycle; else false
  // (and no write): for a unit that holds a write until its bank has a port.
  bool try_write(unsigned bank, size_t addr, T value) {
    const struct {
      unsigned bank;
      size_t addr;
      T v;
    } w{bank, addr, value};
    return write_in_order(&w, &w + 1, [](const auto&) {}) != &w;
  }

  // try_write() of writes [first, last) in order, until one finds its bank's
  // ports taken; returns that one (or last). W has `bank`, `addr` and `v`;
  // written(w) is called for each write made. One loop with the SRAM's state
  // in registers, for a unit that drains a buffer of writes each cycle.
  template <class W, class Written>
  const W* write_in_order(const W* first, const W* last, Written&& written) {
    sync();
    const uint64_t cycle = cycle_;
    const size_t entries = entries_;
    const unsigned banks = banks_, ports = write_ports_;
    uint64_t* const staged_at = staged_at_.data();
    Staged* const staged = staged_.data();
    unsigned count = staged_count_;
    const W* w = first;
    for (; w != last; ++w) {
      const unsigned bank = unsigned(w->bank);
      if (bank >= banks) [[unlikely]]
        fail_address(bank, "write", size_t(w->addr));
      if (writes_now_[bank] == ports) break;
      const size_t addr = size_t(w->addr), i = addr * banks + bank;
      if (addr >= entries || staged_at[i] == cycle) [[unlikely]]
        fail_address(bank, addr >= entries ? "write" : "second write in one cycle to", addr);
      staged_at[i] = cycle;
      staged[count++] = {i, T(w->v)};
      ++writes_now_[bank];
      ++writes_[bank];
      written(*w);
    }
    staged_count_ = count;
    return w;
  }

  // Debug access, no ports, not counted: the value a read would return this cycle.
  T peek(unsigned bank, size_t addr) const {
    if (bank >= banks_ || addr >= entries_) fail_address(bank, "peek", addr);
    const size_t i = addr * banks_ + bank;
    if (cycle_ != clock_->now)
      for (unsigned s = 0; s < staged_count_; ++s)
        if (staged_[s].index == i) return staged_[s].value;
    return data_[i];
  }

  const std::string& name() const { return name_; }
  std::string bank_name(unsigned bank) const { return name_ + ".bank" + std::to_string(bank); }
  unsigned banks() const { return banks_; }
  size_t entries() const { return entries_; }  // per bank
  unsigned bits_per_entry() const { return bits_per_entry_; }
  unsigned read_ports() const { return read_ports_; }
  unsigned write_ports() const { return write_ports_; }
  const uint64_t& bank_storage_bits() const { return bank_storage_bits_; }
  uint64_t storage_bits() const { return bank_storage_bits_ * banks_; }
  const uint64_t& reads() const { return reads_; }  // of each bank: every read is a row read
  const uint64_t& writes(unsigned bank) const { return writes_[bank]; }

  std::string describe(unsigned bank) const {
    return std::to_string(entries_) + " x " + std::to_string(bits_per_entry_) + " bits, " +
           std::to_string(reads_) + " reads, " + std::to_string(writes_[bank]) + " writes";
  }

 private:
  // The first access of a cycle lands the staged writes and resets the port
  // counts (Sram::sync).
  void sync() {
    if (cycle_ != clock_->now) [[unlikely]]
      new_cycle();
  }
  [[gnu::noinline]] void new_cycle() {
    for (unsigned s = 0; s < staged_count_; ++s) data_[staged_[s].index] = staged_[s].value;
    staged_count_ = 0;
    writes_now_ = {};
    reads_now_ = 0;
    cycle_ = clock_->now;
  }

  // The first of the N row reads that fails, in the order reads of bank 0, then
  // bank 1, ... would meet it (each bank's count is the same, so bank 0 fails first).
  [[noreturn, gnu::cold, gnu::noinline]] void fail_rows(const size_t* rows, int n, int b) const {
    if (unsigned(b) != banks_)
      throw SimError("sram '" + name_ + "': a row read of " + std::to_string(b) + " banks from " +
                     std::to_string(banks_));
    for (int r = 0; r < n; ++r) {
      if (reads_now_ + unsigned(r) >= read_ports_)
        throw SimError("sram '" + bank_name(0) + "': read of address " + std::to_string(rows[r]) + " at cycle " +
                       std::to_string(clock_->now) + " exceeds its " + std::to_string(read_ports_) + " read port" +
                       (read_ports_ == 1 ? "" : "s"));
      if (rows[r] >= entries_) fail_address(0, "read", rows[r]);
    }
    throw SimError("sram '" + name_ + "': a row read failed with no failing read");  // unreachable
  }
  [[noreturn, gnu::cold, gnu::noinline]] void fail_address(unsigned bank, const char* op, size_t addr) const {
    throw SimError("sram '" + (bank < banks_ ? bank_name(bank) : name_ + " bank " + std::to_string(bank)) + "': " +
                   op + " address " + std::to_string(addr) + " at cycle " + std::to_string(clock_->now) +
                   " (entries " + std::to_string(entries_) + ")");
  }

  const Clock* clock_;
  std::string name_;
  unsigned banks_;
  size_t entries_;
  unsigned bits_per_entry_, read_ports_, write_ports_;
  uint64_t bank_storage_bits_;
  std::vector<T> data_;               // entry addr of bank q at addr * banks + q
  uint64_t cycle_ = UINT64_MAX;       // of the last access: the staged writes and port counts belong to it
  std::vector<uint64_t> staged_at_;   // per entry: the cycle of its last staged write
  struct Staged {
    size_t index;
    T value;
  };
  std::vector<Staged> staged_;        // this cycle's writes: staged_count_ of banks x write_ports slots
  unsigned staged_count_ = 0;
  unsigned reads_now_ = 0;            // row reads this cycle
  // Per bank: writes this cycle, and in all. Arrays in the object, not vectors,
  // so a write costs no load of where they live.
  std::array<unsigned, kMaxBanks> writes_now_{};
  uint64_t reads_ = 0;
  std::array<uint64_t, kMaxBanks> writes_{};
};

}  // namespace vpsim::sim
