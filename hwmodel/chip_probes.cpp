// Probe registration for traces (docs/traces.md lists every signal). Built only
// when an observer is attached; every getter reads state through const
// accessors, between cycles.
#include <algorithm>

#include "golden/input/errors.h"
#include "hwmodel/chip_parts.h"
#include "hwmodel/cycle_bound.h"

namespace vpsim::hw {

namespace {

using sim::bits_for;
using sim::signed_bits_for;

// Expected changes per cycle (size estimates only), from a vp500 256^3 frame:
// a group index moves every cycle, a beam every G cycles, activity toggles at
// the few stalls, the memory side changes every few cycles.
constexpr double kEveryCycle = 1.0, kPerBeam = 0.02, kPerPlane = 0.001, kActivity = 0.03, kFifo = 0.05,
                 kMemory = 0.4, kBank = 0.005;

// Widths of the signed position signals (-1: none, or the halo beam/column).
struct Widths {
  unsigned plane, slice, beam, group, column;
};

void add_activity(sim::ProbeSet& s, const std::string& unit, const Activity& a) {
  s.add_increase(unit + ".busy", 1, "did its work this cycle (valid and ready: the handshake fired)",
                 [&a] { return a.busy; }, kActivity);
  s.add_increase(unit + ".starved", 1, "no usable input (input not valid)", [&a] { return a.starved; }, kActivity);
  s.add_increase(unit + ".blocked", 1, "output full (output not ready)", [&a] { return a.blocked; }, kActivity);
  s.add_increase(unit + ".stalled", 1, "injected random stall", [&a] { return a.stalled; }, kActivity);
}

// A FIFO's signals, named from the FIFO: "<fifo>.count", ".valid", ".ready".
template <class T>
void add_fifo(sim::ProbeSet& s, const sim::Fifo<T>& f, double rate = kFifo) {
  const std::string& name = f.name();
  s.add_level(name + ".count", bits_for(f.capacity()), "entries held", [&f] { return uint64_t(f.size()); }, rate);
  s.add_level(name + ".valid", 1, "holds an entry: the consumer may take it next cycle",
              [&f] { return uint64_t(!f.empty()); }, rate);
  s.add_level(name + ".ready", 1, "has a free slot next cycle",
              [&f] { return uint64_t(f.size() < f.capacity()); }, rate);
}

// The position of the oldest group a FIFO holds (the one its consumer takes next).
template <class G>
void add_head(sim::ProbeSet& s, const sim::Fifo<G>& f, const Widths& w) {
  const std::string& name = f.name();
  s.add_signed(name + ".plane", w.plane, "plane of the oldest group held (-1: empty)",
               [&f] { return f.peek() ? int64_t(f.peek()->pos.plane) : -1; }, kPerPlane);
  s.add_signed(name + ".beam", w.beam, "beam j of the oldest group held (-1 is the halo beam)",
               [&f] { return f.peek() ? int64_t(f.peek()->pos.j) : -1; }, kPerBeam);
  s.add_signed(name + ".group", w.group, "group g of the oldest group held (-1: empty)",
               [&f] { return f.peek() ? int64_t(f.peek()->pos.g) : -1; }, kEveryCycle);
}

// Lane q's view of a link: the sample-grid column of the oldest group held, and
// whether the lane holds a sample (a column of the grid; for shaded groups, a
// sample inside the volume).
template <int P, class G>
void add_lanes(sim::ProbeSet& s, const sim::Fifo<G>& f, int columns, const Widths& w) {
  const std::string link = f.name().substr(f.name().find('.') + 1);  // "link.samples" -> "pipe<q>.samples"
  for (int q = 0; q < P; ++q) {
    const std::string n = "pipe" + std::to_string(q) + "." + link;
    s.add_signed(n + ".column", w.column, "sample-grid column i of this lane in the oldest group held",
                 [&f, q] { return f.peek() ? int64_t(-1 + f.peek()->pos.g * P + q) : -1; }, kEveryCycle);
    s.add_level(n + ".valid", 1, "this lane holds a sample", [&f, q, columns] {
      const G* g = f.peek();
      if (!g) return uint64_t(0);
      if constexpr (requires { g->valid; }) return uint64_t((g->valid >> q) & 1u);
      return uint64_t(-1 + g->pos.g * P + q <= columns);
    }, kPerBeam);
  }
}

// The plane of the newest group a FIFO received (its producer's last output).
template <class G>
std::function<int()> newest_plane(const sim::Fifo<G>& f) {
  return [&f] {
    const G* g = f.pushes() ? f.entry(f.pushes() - 1) : nullptr;
    return g ? g->pos.plane : -1;
  };
}

// ---- The memory side: the same for every P and C, so compiled once rather than
// in each of make_chip_probes's instantiations.

// Slice slots holding a slice still needed. Entries are (section, slice) pairs in
// loading order (slice_memory.h).
std::function<uint64_t()> slots_used(const SliceLoader& ld) {
  return [&ld] { return uint64_t(ld.entries_allocated() - std::min(ld.entries_allocated(), ld.entries_released())); };
}

// Named as their stats; "slices.reads" is the sum of the banks' "slices.bank<q>.reads".
void add_memory_counters(ChipProbes& cp, const SliceMemory& slices, const SliceLoader& loader,
                         const VoxelMemory& mem) {
  const std::string& m = mem.name();
  auto total = [&mem](uint64_t VoxelMemory::Counters::*field) { return [&mem, field] { return mem.totals().*field; }; };
  using N = VoxelMemory::Counters;
  cp.counters = {
      {m + ".bursts", "bursts", total(&N::bursts)},
      {m + ".bytes", "bytes", [&mem] { return mem.bytes_read(); }},
      {m + ".row_hits", "bursts", total(&N::row_hits)},
      {m + ".row_misses", "bursts", total(&N::row_misses)},
      {m + ".activates", "commands", total(&N::activates)},
      {m + ".precharges", "commands", total(&N::precharges)},
      {m + ".refreshes", "commands", total(&N::refreshes)},
      {"loader.bursts_requested", "bursts", [&loader] { return loader.requested_bursts(); }},
      // a row read reads every bank
      {slices.banks().name() + ".reads", "voxels",
       [&slices] { return uint64_t(slices.pipelines()) * slices.banks().reads(); }},
      {"loader.slice_writes", "voxels", [&loader] { return loader.voxel_writes(); }},
  };
}

// The slice memories, the loader and the voxel memory.
void add_memory_signals(sim::ProbeSet& s, const SliceMemory& slices, const SliceLoader& ld, const VoxelMemory& mem) {
  const SdramConfig& mc = mem.config();
  const auto& banks = slices.banks();
  for (int q = 0; q < slices.pipelines(); ++q) {
    const std::string n = banks.bank_name(unsigned(q));
    s.add_increase(n + ".reads", bits_for(4), "voxel reads this cycle (the sequencer's four slices)",
                   [&banks] { return banks.reads(); }, kActivity);
    s.add_increase(n + ".writes", bits_for(SliceMemory::kWritePorts), "voxel writes this cycle (the loader)",
                   [&banks, q] { return banks.writes(unsigned(q)); }, kMemory);
  }
  const int slots = slices.slots();
  s.add_level("loader.slots_used", bits_for(uint64_t(slots)), "slice slots holding a slice still needed",
              slots_used(ld), kPerPlane);
  s.add_level("loader.slices_complete", bits_for(uint64_t(slots)), "of those, slices wholly on chip", [&ld] {
    uint64_t n = 0;
    for (int k = std::max(0, ld.entries_released()); k < ld.entries_allocated(); ++k) n += ld.complete(k);
    return n;
  }, kPerPlane);
  s.add_level("loader.write_buffer", 16, "voxel writes waiting in the de-skew buffer",
              [&ld] { return uint64_t(ld.write_buffer()); }, kMemory);
  s.add_level("loader.request_queue", bits_for(2 * uint64_t(mem.mapper().bursts())), "bursts queued, not yet requested",
              [&ld] { return uint64_t(ld.queued_bursts()); }, kMemory);
  s.add_increase("loader.bursts_requested", 1, "a burst request issued this cycle",
                 [&ld] { return ld.requested_bursts(); }, kMemory);
  // ---- the voxel memory
  add_fifo(s, mem.response_fifo(), kMemory);
  const unsigned per_tick = unsigned((mc.mem_ratio() + mc.pipe_ratio() - 1) / mc.pipe_ratio());
  const unsigned cmd_bits = bits_for(per_tick);
  for (unsigned m = 0; m < mem.modules(); ++m) {
    const std::string n = mem.name() + ".m" + std::to_string(m);
    const VoxelMemory::Counters& k = mem.counters(m);
    add_fifo(s, mem.request_fifo(m), kMemory);
    s.add_level(n + ".queued", bits_for(mc.queue_depth), "requests in the controller's queue",
                [&mem, m] { return uint64_t(mem.queued(m)); }, kMemory);
    s.add_level(n + ".in_flight", bits_for(mc.return_depth), "READs issued, data not yet delivered",
                [&mem, m] { return uint64_t(mem.in_flight(m)); }, kMemory);
    s.add_level(n + ".refresh_due", 8, "REFRESHes owed",
                [&mem, m] { return uint64_t(std::min(255u, mem.refresh_due(m))); }, kBank);
    s.add_increase(n + ".busy", 1, "a request queued or in flight", [&k] { return k.busy; }, kActivity);
    s.add_increase(n + ".activates", cmd_bits, "ACTIVATE commands this pipeline cycle", [&k] { return k.activates; },
                   kBank);
    s.add_increase(n + ".reads", cmd_bits, "READ commands this pipeline cycle (row hits + row misses)",
                   [&k] { return k.row_hits + k.row_misses; }, kMemory);
    s.add_increase(n + ".precharges", cmd_bits, "PRECHARGE commands this pipeline cycle", [&k] { return k.precharges; },
                   kBank);
    s.add_increase(n + ".refreshes", cmd_bits, "REFRESH commands this pipeline cycle", [&k] { return k.refreshes; },
                   kBank);
    for (unsigned b = 0; b < mc.banks; ++b) {
      const std::string bn = n + ".bank" + std::to_string(b);
      s.add_level(bn + ".open", 1, "a row is open (activated)",
                  [&mem, m, b] { return uint64_t(mem.open_row(m, b) >= 0); }, kBank);
      s.add_signed(bn + ".row", signed_bits_for(mc.rows_per_bank()), "the open row (-1: precharged)",
                   [&mem, m, b] { return mem.open_row(m, b); }, kBank);
    }
  }
}

// A FIFO's fill, for timelines: its signal "<fifo>.count".
template <class T>
void add_fifo_buffer(ChipProbes& cp, const sim::Fifo<T>& f) {
  cp.buffers.push_back({f.name() + ".count", f.capacity(), [&f] { return uint64_t(f.size()); }});
}

// The memory side's buffers for timelines, after the pipelines' links.
void add_memory_buffers(ChipProbes& cp, const SliceMemory& slices, const SliceLoader& ld, const VoxelMemory& mem) {
  cp.buffers.push_back({"loader.slots_used", uint64_t(slices.slots()), slots_used(ld)});
  cp.buffers.push_back(
      {"loader.write_buffer", SliceLoader::kWriteBuffer, [&ld] { return uint64_t(ld.write_buffer()); }});
  add_fifo_buffer(cp, mem.response_fifo());
  for (unsigned m = 0; m < mem.modules(); ++m) add_fifo_buffer(cp, mem.request_fifo(m));
}

}  // namespace

const CounterTrace& ChipProbes::counter(const std::string& name) const {
  for (const CounterTrace& c : counters)
    if (c.name == name) return c;
  VPSIM_CHECK(!"a counter of ChipProbes::counters");
  return counters.front();
}

template <int P, bool C>
std::unique_ptr<ChipProbes> make_chip_probes(const ChipParts<P, C>& c) {
  auto out = std::make_unique<ChipProbes>();
  ChipProbes& cp = *out;
  sim::ProbeSet& s = cp.signals;
  const FrameSetup& f = c.frame;
  const VoxelMemory& mem = c.memory;

  cp.clock_mhz = c.config.clock_mhz();
  cp.pipelines = P;
  cp.planes = f.planes;
  cp.supersampling = f.supersampling;
  cp.plane_order = c.planes;
  cp.sections = c.sections;
  cp.section = [&q = c.sequencer] { return q.section(); };
  cp.planes_issued = [&q = c.sequencer] { return q.planes_read(); };
  cp.estimated_cycles = cycle_bound(c.config, f);
  add_memory_counters(cp, c.slices, c.loader, mem);
  cp.counters.push_back({"samples", "samples", [&k = c.compositor] { return k.samples; }});  // the summary's

  // ---- the chip and the interpolation module's sequencer
  const int ni = f.pdims[0], groups = c.slices.groups_per_beam();
  const Widths w{signed_bits_for(uint64_t(f.planes)), signed_bits_for(uint64_t(f.pdims[2])),
                 signed_bits_for(uint64_t(f.pdims[1]) + 1), signed_bits_for(uint64_t(groups)),
                 signed_bits_for(uint64_t(groups) * P)};
  s.add_level("chip.cycle", 32, "pipeline clock cycle (low 32 bits)", [&k = c.clock] { return k.now & 0xffffffffu; },
              kEveryCycle);
  const auto& seq = c.sequencer;
  add_activity(s, "interp.sequencer", seq.activity);
  s.add_signed("interp.sequencer.section", signed_bits_for(uint64_t(cp.sections)),
               "section being issued (index in processing order; the section count when done)",
               [&seq] { return seq.section(); }, kPerPlane);
  s.add_signed("interp.sequencer.plane", w.plane, "sample plane being issued (-1: done)",
               [&seq] { return seq.plane(); }, kPerPlane);
  s.add_signed("interp.sequencer.slice", w.slice, "voxel slice t of that plane (-1: done)",
               [&seq, &f] { return seq.plane() < 0 ? -1 : f.slice_of(seq.plane()); }, kPerPlane);
  s.add_signed("interp.sequencer.beam", w.beam, "beam j to issue next (-1 .. Nj)", [&seq] { return seq.beam(); },
               kPerBeam);
  s.add_signed("interp.sequencer.group", w.group, "group g to issue next", [&seq] { return seq.group(); },
               kEveryCycle);
  s.add_level("interp.sequencer.planes_done", bits_for(uint64_t(f.planes) * uint64_t(cp.sections)),
              "planes issued completely, over all sections", [&seq] { return uint64_t(seq.planes_read()); },
              kPerPlane);
  add_fifo(s, c.columns);
  add_head(s, c.columns, w);
  add_activity(s, "interp.lerp_i", c.interp_i.activity);
  add_fifo(s, c.lerped);
  add_head(s, c.lerped, w);
  add_activity(s, "interp.lerp_jk", c.interp_jk.activity);
  add_fifo(s, c.interp_jk.beam_fifo());
  add_head(s, c.interp_jk.beam_fifo(), w);
  add_fifo(s, c.samples);
  add_head(s, c.samples, w);
  // ---- gradient, shading, compositing
  add_activity(s, "gradient", c.gradient.activity);
  add_fifo(s, c.gradient.beam1());
  add_head(s, c.gradient.beam1(), w);
  add_fifo(s, c.gradient.beam2());
  add_fifo(s, c.gradients);
  add_head(s, c.gradients, w);
  add_activity(s, "shading", c.shader.activity);
  add_fifo(s, c.shaded);
  add_head(s, c.shaded, w);
  add_activity(s, "compositing", c.compositor.activity);
  s.add_level("compositing.flushing", 1, "finishing the last section's rays into the base-plane memory",
              [&k = c.compositor] { return uint64_t(k.finishing()); }, kPerPlane);
  s.add_total("compositing.pixels_written", bits_for(uint64_t(f.base_width) * uint64_t(f.base_height)),
              "rays finished into the base-plane memory", [&k = c.compositor] { return uint64_t(k.pixels_written); },
              kPerPlane);
  const auto& states = c.compositor.states();
  // As wide as the SRAM's ports: the lanes' and the mover's.
  s.add_increase("compositor.ray_states.reads", bits_for(states.read_ports()), "ray-state reads this cycle",
                 [&states] { return states.reads(); }, kPerBeam);
  s.add_increase("compositor.ray_states.writes", bits_for(states.write_ports()), "ray-state writes this cycle",
                 [&states] { return states.writes(); }, kPerBeam);
  // ---- the pipelines, lane by lane
  add_lanes<P>(s, c.columns, ni, w);
  add_lanes<P>(s, c.lerped, ni, w);
  add_lanes<P>(s, c.samples, ni, w);
  add_lanes<P>(s, c.gradients, ni, w);
  add_lanes<P>(s, c.shaded, ni, w);
  add_memory_signals(s, c.slices, c.loader, mem);

  // ---- units and buffers for timelines and per-plane series. A unit's plane is
  // that of the group it took or made in a busy cycle: the newest entry of the
  // FIFO it pushes in every busy cycle (or, draining, the last it pushed).
  auto shaded_plane = [&k = c.compositor, &sh = c.shaded] {
    if (k.finishing()) return kFlushPlane;
    const ShadedGroup<P>* g = sh.pops() ? sh.entry(sh.pops() - 1) : nullptr;  // readable in the cycle of its pop
    return g ? g->pos.plane : -1;
  };
  const auto on = [](const auto& fifo) { return "no usable group on " + fifo.name(); };
  const auto full = [](const auto& fifo) { return fifo.name() + " full"; };
  cp.units = {
      {"interp.sequencer", &seq.activity, newest_plane(c.columns), "waiting for the plane's slices (voxels not on chip)",
       full(c.columns)},
      {"interp.lerp_i", &c.interp_i.activity, newest_plane(c.lerped), on(c.columns), full(c.lerped)},
      // lerp_jk and gradient always push into their beam FIFO when they take a group
      {"interp.lerp_jk", &c.interp_jk.activity, newest_plane(c.interp_jk.beam_fifo()), on(c.lerped),
       c.samples.name() + " or the beam FIFO full (or the beam FIFO empty while draining)"},
      {"gradient", &c.gradient.activity, newest_plane(c.gradient.beam1()), on(c.samples),
       c.gradients.name() + " or a beam FIFO not ready"},
      {"shading", &c.shader.activity, newest_plane(c.shaded), on(c.gradients), full(c.shaded)},
      {"compositing", &c.compositor.activity, shaded_plane, on(c.shaded), "never"},
  };
  add_fifo_buffer(cp, c.columns);
  add_fifo_buffer(cp, c.lerped);
  add_fifo_buffer(cp, c.interp_jk.beam_fifo());
  add_fifo_buffer(cp, c.samples);
  add_fifo_buffer(cp, c.gradient.beam1());
  add_fifo_buffer(cp, c.gradient.beam2());
  add_fifo_buffer(cp, c.gradients);
  add_fifo_buffer(cp, c.shaded);
  add_memory_buffers(cp, c.slices, c.loader, mem);
  return out;
}

#define VPSIM_PROBES_FOR(P)                                                                  \
  template std::unique_ptr<ChipProbes> make_chip_probes<P, false>(const ChipParts<P, false>&); \
  template std::unique_ptr<ChipProbes> make_chip_probes<P, true>(const ChipParts<P, true>&);
VPSIM_PROBES_FOR(1)
VPSIM_PROBES_FOR(2)
VPSIM_PROBES_FOR(4)
VPSIM_PROBES_FOR(8)
VPSIM_PROBES_FOR(16)
#undef VPSIM_PROBES_FOR

}  // namespace vpsim::hw
