#include "hwmodel/voxel_memory/voxel_memory.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "golden/input/errors.h"
#include "hwmodel/config_error.h"
#include "sim/error.h"

namespace vpsim::hw {

namespace {

const SdramConfig& validated(const SdramConfig& c) {
  c.validate();
  return c;
}

// On-chip bits of one FIFO entry: a 32-bit burst address and a 16-bit tag (the model
// carries 64 bits of tag for the consumer's convenience; hardware needs far fewer).
constexpr unsigned kRequestBits = 32 + 16;

}  // namespace

VoxelMemory::VoxelMemory(const sim::Clock& clock, const SdramConfig& config, const Volume& volume,
                         std::string name)
    : Unit(clock, std::move(name)), clock_(&clock), config_(validated(config)), mapper_(config_, volume.dims),
      response_(clock, this->name() + ".responses", config_.response_fifo_depth,
                kRequestBits + kBurstWords * config_.word_bits) {
  if (volume.bits > int(config_.word_bits))
    throw ConfigError("memory.word_bits", "a " + std::to_string(volume.bits) + "-bit volume does not fit " +
                                              std::to_string(config_.word_bits) + "-bit voxel words");
  VPSIM_CHECK_EQ(volume.voxels.size(), volume.voxel_count());
  pipe_ratio_ = config_.pipe_ratio();
  mem_whole_ = config_.mem_ratio() / pipe_ratio_;
  mem_rem_ = config_.mem_ratio() % pipe_ratio_;
  beats_ = config_.beat_cycles();
  read_gap_ = std::max(config_.t_ccd, beats_);    // READ to READ: tCCD, and the data bus
  read_to_done_ = config_.t_cl + beats_ - 1;      // READ to the cycle of the last beat

  modules_.resize(config_.modules);
  for (unsigned m = 0; m < config_.modules; ++m) {
    Module& mod = modules_[m];
    mod.requests = std::make_unique<sim::Fifo<BurstRequest>>(
        clock, this->name() + ".m" + std::to_string(m) + ".requests", config_.request_fifo_depth, kRequestBits);
    mod.banks.resize(config_.banks);
    mod.ret.resize(config_.return_depth);
    if (config_.t_refi) mod.next_refresh = config_.t_refi;
  }
  // Load the volume the way the host would: every burst written (padding reads 0,
  // as the array starts).
  storage_ = sim::ZeroedArray<uint16_t>(size_t(mapper_.bursts()) * kBurstWords);
  store(volume);
}

// Row by row of the volume: along x the burst id grows by one every 8 (linear) or 2
// (mini-blocks) voxels, and the word within the burst cycles through x's low bits.
void VoxelMemory::store(const Volume& volume) {
  const bool linear = config_.layout == VoxelLayout::Linear;
  const size_t nx = size_t(volume.dims[0]);
  for (int z = 0; z < volume.dims[2]; ++z)
    for (int y = 0; y < volume.dims[1]; ++y) {
      const uint16_t* src = &volume.voxels[volume.index(0, y, z)];
      uint16_t* dst = &storage_[size_t(mapper_.burst_of(0, y, z)) * kBurstWords + mapper_.word_of(0, y, z)];
      if (linear) {  // the row's bursts are consecutive: one copy
        std::memcpy(dst, src, nx * sizeof *src);
        continue;
      }
      size_t x = 0;  // mini-blocks: voxel pairs along x, one burst apart
      for (; x + 1 < nx; x += 2) std::memcpy(dst + x / 2 * kBurstWords, src + x, 2 * sizeof *src);
      if (x < nx) dst[x / 2 * kBurstWords] = src[x];
    }
}

// ------------------------------------------------------------------ the cycle

void VoxelMemory::tick() {
  const bool stalled = stall_ && stall_->stall();
  if (config_.ideal) return tick_ideal(stalled);

  // The memory cycles [mem_now_, end) that fall into this pipeline cycle: the whole
  // part of the ratio, plus one whenever the remainders add up to a pipeline cycle.
  acc_ += mem_rem_;
  uint64_t end = mem_now_ + mem_whole_;
  if (acc_ >= pipe_ratio_) acc_ -= pipe_ratio_, ++end;
  // Per module: take at most one request into the queue, then run its cycles from
  // its wake-up on (a sleeping module issues nothing before `wake`). Busy counts the
  // state after delivery: deliver() takes back the cycles of modules it empties.
  // Locals: the calls below could write any member, so the compiler would reload them.
  uint64_t ready = 0;  // bit m: module m's oldest read has its last beat
  Module* const mods = modules_.data();
  const unsigned count = unsigned(modules_.size()), depth = config_.queue_depth;
  const uint64_t start = mem_now_;
  for (unsigned m = 0; m < count; ++m) {
    Module& mod = mods[m];
    if (mod.q_count < depth && mod.requests->can_pop()) accept(m);
    for (uint64_t t = std::max(mod.wake, start); t < end; t = std::max(t + 1, mod.wake)) module_cycle(mod, t);
    ready |= mod.next_done < end ? uint64_t(1) << m : 0;
    mod.n.busy += (mod.q_count | mod.r_count) != 0;
  }
  mem_now_ = end;

  // Bursts whose last beat has arrived go to the response FIFO; the module that
  // delivers first turns every unstalled cycle, whether or not one is ready.
  if (!stalled) {
    const unsigned first = rr_;
    rr_ = rr_ + 1 == count ? 0 : rr_ + 1;
    if (ready) deliver(first, ready);
  }
}

void VoxelMemory::accept(unsigned m) {
  Module& mod = modules_[m];
  const BurstRequest r = mod.requests->pop();
  if (r.burst >= mapper_.bursts())
    throw sim::SimError(name() + ": burst " + std::to_string(r.burst) + " requested at cycle " +
                        std::to_string(clock_->now) + " does not exist (" + std::to_string(mapper_.bursts()) +
                        " bursts)");
  const BurstLocation l = r.located ? r.where : mapper_.location(r.burst);
  if (l.module != m)
    throw sim::SimError(name() + ": burst " + std::to_string(r.burst) + " lives in module " +
                        std::to_string(l.module) + " but was requested from module " + std::to_string(m) +
                        " at cycle " + std::to_string(clock_->now));
  mod.queue[(mod.q_head + mod.q_count++) % kQueueSlots] =
      Pending{r.tag, clock_->now, r.burst, l.row, l.bank, false};
  ++mod.banks[l.bank].queued;
  mod.wake = std::min(mod.wake, first_chance(mod));
}

// The earliest memory cycle in which the request just queued (the youngest) could
// issue a command, for accept(): what the module waits on for the older ones is
// already in its wake. A bank an older request needs is theirs first (their READ
// wakes the module); an open row for it waits for it to be the oldest. A READ that
// lacks a return slot waits for deliver(). Never later than the next refresh.
uint64_t VoxelMemory::first_chance(const Module& mod) const {
  const unsigned last = mod.q_count - 1;
  const Pending& p = mod.queue[(mod.q_head + last) % kQueueSlots];
  const Bank& b = mod.banks[p.bank];
  uint64_t t = kNever;
  if (b.queued > 1)  // an older request needs this bank
    ;
  else if (b.open_row == p.row)
    t = last == 0 && mod.r_count < config_.return_depth ? std::max(b.read_ok, mod.read_any_ok) : kNever;
  else if (b.open_row >= 0)
    t = b.pre_ok;
  else
    t = std::max(b.act_ok, mod.act_any_ok);
  return std::min(t, mod.next_refresh);
}

// PRECHARGE: the bank closes; it may activate again tRP later. One command
// this memory cycle, so the module looks again in the next.
void VoxelMemory::precharge(Module& mod, Bank& b, uint64_t now) {
  b.open_row = -1;
  b.act_ok = std::max(b.act_ok, now + config_.t_rp);
  ++mod.n.precharges;
  mod.wake = now + 1;
}

// One memory cycle of one module: at most one command. Priority: refresh when due;
// else the oldest request's READ; else a PRECHARGE or ACTIVATE for the oldest request
// of each bank, oldest first. Whatever cannot issue yet tells when it could, so the
// module sleeps until then or until a request or a free return slot arrives (tick()
// calls this only for now >= wake).
void VoxelMemory::module_cycle(Module& mod, uint64_t now) {
  while (now >= mod.next_refresh) {
    ++mod.refresh_due;
    mod.next_refresh += config_.t_refi;
  }
  if (mod.refresh_due) return refresh_step(mod, now);
  if (mod.q_count == 0) {
    mod.wake = mod.next_refresh;
    return;
  }
  uint64_t wake = mod.next_refresh;

  Pending& head = mod.queue[mod.q_head];
  Bank& hb = mod.banks[head.bank];
  if (hb.open_row == head.row && mod.r_count < config_.return_depth) {
    const uint64_t t = std::max(hb.read_ok, mod.read_any_ok);
    if (now >= t) {  // READ
      mod.read_any_ok = now + read_gap_;
      hb.pre_ok = std::max(hb.pre_ok, now + beats_);  // the burst leaves the row before it closes
      ++(head.activated ? mod.n.row_misses : mod.n.row_hits);
      unsigned r = mod.r_head + mod.r_count++;
      if (r >= config_.return_depth) r -= config_.return_depth;
      mod.ret[r] = InFlight{head.tag, head.accepted, now + read_to_done_, head.burst};
      if (mod.r_count == 1) mod.next_done = now + read_to_done_;
      // The data are wanted tCL + burst cycles from now: fetch the host's copy meanwhile.
      __builtin_prefetch(&storage_[size_t(head.burst) * kBurstWords]);
      --hb.queued;
      mod.q_head = (mod.q_head + 1) % kQueueSlots;
      --mod.q_count;
      mod.wake = now + 1;
      return;
    }
    wake = std::min(wake, t);
  }  // with no return slot: wait for deliver() to free one (it resets wake)

  uint32_t claimed = 0;  // banks that an older request already needs
  for (unsigned i = 0; i < mod.q_count; ++i) {
    Pending& p = mod.queue[(mod.q_head + i) % kQueueSlots];
    const uint32_t bit = uint32_t(1) << p.bank;
    if (claimed & bit) continue;
    claimed |= bit;
    Bank& b = mod.banks[p.bank];
    if (b.open_row == p.row) continue;  // ready; waits for its turn to READ
    if (b.open_row >= 0) {
      if (now >= b.pre_ok) return precharge(mod, b, now);
      wake = std::min(wake, b.pre_ok);
    } else {
      const uint64_t t = std::max(b.act_ok, mod.act_any_ok);
      if (now >= t) {  // ACTIVATE
        b.open_row = p.row;
        b.read_ok = now + config_.t_rcd;
        b.pre_ok = now + config_.t_ras;
        b.act_ok = now + config_.t_rc;
        mod.act_any_ok = now + config_.t_rrd;
        p.activated = true;
        ++mod.n.activates;
        mod.wake = now + 1;
        return;
      }
      wake = std::min(wake, t);
    }
  }
  mod.wake = wake;
}

// Refresh: no new READ or ACTIVATE; close every open bank (one PRECHARGE per cycle,
// each when tRAS and its last burst allow), then REFRESH once every bank could
// activate (tRP, tRC met). Nothing may activate for tRFC after it.
void VoxelMemory::refresh_step(Module& mod, uint64_t now) {
  uint64_t wake = kNever, ready = 0;
  bool open = false;
  for (Bank& b : mod.banks) {
    if (b.open_row >= 0) {
      open = true;
      if (now >= b.pre_ok) return precharge(mod, b, now);
      wake = std::min(wake, b.pre_ok);
    }
    ready = std::max(ready, b.act_ok);
  }
  if (open) {
    mod.wake = wake;
    return;
  }
  if (now < ready) {
    mod.wake = ready;
    return;
  }
  for (Bank& b : mod.banks) b.act_ok = now + config_.t_rfc;
  --mod.refresh_due;
  ++mod.n.refreshes;
  mod.wake = now + 1;
}

void VoxelMemory::respond(Module& mod, uint64_t tag, uint32_t burst, uint64_t accepted) {
  BurstResponse r;
  r.tag = tag;
  r.burst = burst;
  std::memcpy(r.words.data(), &storage_[size_t(burst) * kBurstWords], sizeof r.words);
  response_.push(r);
  const uint64_t latency = clock_->now + 1 - accepted;  // visible to the consumer next cycle
  latency_sum_ += latency;
  latency_max_ = std::max(latency_max_, latency);
  ++mod.n.bursts;
}

// Modules take turns being first (`first`), so a nearly full response FIFO starves
// none of them. Only the modules in `ready` have a burst due: walking the mask from
// `first` up, then below it, spares a data-dependent test per module.
void VoxelMemory::deliver(unsigned first, uint64_t ready) {
  const uint64_t from_first = ready & (~uint64_t(0) << first);
  for (uint64_t bits : {from_first, ready ^ from_first})
    for (; bits; bits &= bits - 1)
      if (!drain(modules_[unsigned(std::countr_zero(bits))])) return;
}

// Delivers the module's bursts whose last beat has arrived while the response FIFO
// has room; false once it is full.
bool VoxelMemory::drain(Module& mod) {
  while (mod.next_done < mem_now_) {
    if (!response_.can_push()) return false;
    const InFlight& f = mod.ret[mod.r_head];
    respond(mod, f.tag, f.burst, f.accepted);
    if (++mod.r_head == config_.return_depth) mod.r_head = 0;
    mod.next_done = mod.r_count > 1 ? mod.ret[mod.r_head].done : kNever;
    // The oldest request's READ waits only when every return slot is taken (its
    // module_cycle() leaves it out of the wake-up): now one is free.
    if (mod.r_count-- == config_.return_depth) mod.wake = 0;
    mod.n.busy -= (mod.q_count | mod.r_count) == 0;  // idle at the end of this cycle after all
  }
  return true;
}

// Ideal memory: a request accepted in cycle t is answered in t (visible in t+1), one
// per module per cycle, as long as the response FIFO has room.
void VoxelMemory::tick_ideal(bool stalled) {
  const unsigned count = unsigned(modules_.size());
  unsigned m = rr_;
  rr_ = rr_ + 1 == count ? 0 : rr_ + 1;
  for (unsigned i = 0; i < count; ++i, m = m + 1 == count ? 0 : m + 1) {
    Module& mod = modules_[m];
    if (stalled || !mod.requests->can_pop() || !response_.can_push()) continue;
    accept(m);
    const Pending& p = mod.queue[mod.q_head];
    mod.q_count = 0;
    --mod.banks[p.bank].queued;
    respond(mod, p.tag, p.burst, p.accepted);
    ++mod.n.busy;
  }
}

// ------------------------------------------------------------------ reporting

bool VoxelMemory::idle() const {
  for (const Module& mod : modules_)
    if (mod.q_count || mod.r_count || !mod.requests->empty()) return false;
  return true;
}

VoxelMemory::Counters VoxelMemory::totals() const {
  Counters t;
  for (const Module& mod : modules_) {
    t.bursts += mod.n.bursts;
    t.row_hits += mod.n.row_hits;
    t.row_misses += mod.n.row_misses;
    t.activates += mod.n.activates;
    t.precharges += mod.n.precharges;
    t.refreshes += mod.n.refreshes;
    t.busy += mod.n.busy;
  }
  return t;
}

double VoxelMemory::latency_avg() const {
  const uint64_t n = totals().bursts;
  return n ? double(latency_sum_) / double(n) : 0.0;
}

double VoxelMemory::bytes_per_cycle() const {
  return clock_->now ? double(bytes_read()) / double(clock_->now) : 0.0;
}

double VoxelMemory::gbytes_per_s() const { return bytes_per_cycle() * config_.pipeline_clock_mhz * 1e-3; }

std::string VoxelMemory::describe() const {
  std::string s;
  for (unsigned m = 0; m < modules_.size(); ++m) {
    const Module& mod = modules_[m];
    s.append("m").append(std::to_string(m)).append(": ").append(std::to_string(mod.q_count)).append(" queued, ");
    s.append(std::to_string(mod.r_count)).append(" in flight").append(mod.refresh_due ? ", refresh due; " : "; ");
  }
  return s.append("memory cycle ").append(std::to_string(mem_now_));
}

void VoxelMemory::register_stats(sim::Registry& registry) {
  for (const Module& mod : modules_) registry.add(*mod.requests, false);
  registry.add(response_, false);
  registry.add_unit(name(), [this] { return describe(); });
  sim::Stats& st = registry.stats();
  for (unsigned m = 0; m < modules_.size(); ++m) {
    const std::string p = name() + ".m" + std::to_string(m);
    const Counters& n = modules_[m].n;
    st.add_counter(p + ".bursts", "bursts", "bursts delivered", &n.bursts);
    st.add_counter(p + ".row_hits", "bursts", "READs to an open row", &n.row_hits);
    st.add_counter(p + ".row_misses", "bursts", "READs that needed an ACTIVATE", &n.row_misses);
    st.add_counter(p + ".activates", "commands", "ACTIVATE commands", &n.activates);
    st.add_counter(p + ".precharges", "commands", "PRECHARGE commands", &n.precharges);
    st.add_counter(p + ".refreshes", "commands", "REFRESH commands", &n.refreshes);
    st.add_counter(p + ".busy", "cycles", "pipeline cycles with a request queued or in flight", &n.busy);
  }
  auto total = [this](uint64_t Counters::*field) {
    return [this, field] { return double(totals().*field); };
  };
  st.add_value(name() + ".bursts", "bursts", "bursts delivered, all modules", total(&Counters::bursts));
  st.add_value(name() + ".bytes", "bytes", "bytes delivered (bursts x burst bytes)", [this] { return double(bytes_read()); });
  st.add_value(name() + ".row_hits", "bursts", "READs to an open row, all modules", total(&Counters::row_hits));
  st.add_value(name() + ".row_misses", "bursts", "READs that needed an ACTIVATE, all modules", total(&Counters::row_misses));
  st.add_value(name() + ".row_hit_rate", "fraction", "row hits / READs", [this] {
    const Counters t = totals();
    return t.row_hits + t.row_misses ? double(t.row_hits) / double(t.row_hits + t.row_misses) : 0.0;
  });
  st.add_value(name() + ".activates", "commands", "ACTIVATE commands, all modules", total(&Counters::activates));
  st.add_value(name() + ".precharges", "commands", "PRECHARGE commands, all modules", total(&Counters::precharges));
  st.add_value(name() + ".refreshes", "commands", "REFRESH commands, all modules", total(&Counters::refreshes));
  st.add_counter(name() + ".mem_cycles", "mem_cycles", "memory-clock cycles simulated", &mem_now_);
  st.add_value(name() + ".bandwidth", "bytes/cycle", "bytes delivered per pipeline cycle", [this] { return bytes_per_cycle(); });
  st.add_value(name() + ".bandwidth_gbs", "GB/s", "bytes delivered per second at the pipeline clock (1 GB = 1e9 B)",
               [this] { return gbytes_per_s(); });
  st.add_value(name() + ".peak_bandwidth", "bytes/cycle", "modules x bus width x memory clock, per pipeline cycle",
               [this] { return config_.peak_bytes_per_pipeline_cycle(); });
  st.add_value(name() + ".latency_avg", "cycles", "mean pipeline cycles from accepting a request to its response being visible",
               [this] { return latency_avg(); });
  st.add_counter(name() + ".latency_max", "cycles", "longest such latency", &latency_max_);
}

}  // namespace vpsim::hw
