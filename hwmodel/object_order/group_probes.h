// What traces see of the groups on a link (hwmodel/object_order/groups.h):
// the position of the oldest group a FIFO holds, each lane's view of it, and
// the plane of the newest group pushed (its producer's last output).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "golden/frame/frame.h"
#include "hwmodel/probe_builder.h"
#include "sim/fifo.h"

namespace vpsim::hw {

// Widths of the signed position signals (-1: none, or the halo beam/column).
struct PositionWidths {
  unsigned plane, slice, beam, group, column;
  PositionWidths(const FrameSetup& f, int groups, int pipelines)
      : plane(sim::signed_bits_for(uint64_t(f.planes))), slice(sim::signed_bits_for(uint64_t(f.pdims[2]))),
        beam(sim::signed_bits_for(uint64_t(f.pdims[1]) + 1)), group(sim::signed_bits_for(uint64_t(groups))),
        column(sim::signed_bits_for(uint64_t(groups) * uint64_t(pipelines))) {}
};

// The position of the oldest group a FIFO holds (the one its consumer takes next).
template <class G>
void add_head(sim::ProbeSet& s, const sim::Fifo<G>& f, const PositionWidths& w) {
  const std::string& name = f.name();
  s.add_signed(name + ".plane", w.plane, "plane of the oldest group held (-1: empty)",
               [&f] { return f.peek() ? int64_t(f.peek()->pos.plane) : -1; }, rate::kPerPlane);
  s.add_signed(name + ".beam", w.beam, "beam j of the oldest group held (-1 is the halo beam)",
               [&f] { return f.peek() ? int64_t(f.peek()->pos.j) : -1; }, rate::kPerBeam);
  s.add_signed(name + ".group", w.group, "group g of the oldest group held (-1: empty)",
               [&f] { return f.peek() ? int64_t(f.peek()->pos.g) : -1; }, rate::kEveryCycle);
}

// Lane q's view of a link: the sample-grid column of the oldest group held, and
// whether the lane holds a sample (a column of the grid; for shaded groups, a
// sample inside the volume).
template <int P, class G>
void add_lanes(sim::ProbeSet& s, const sim::Fifo<G>& f, int columns, const PositionWidths& w) {
  const std::string link = f.name().substr(f.name().find('.') + 1);  // "link.samples" -> "pipe<q>.samples"
  for (int q = 0; q < P; ++q) {
    const std::string n = "pipe" + std::to_string(q) + "." + link;
    s.add_signed(n + ".column", w.column, "sample-grid column i of this lane in the oldest group held",
                 [&f, q] { return f.peek() ? int64_t(-1 + f.peek()->pos.g * P + q) : -1; }, rate::kEveryCycle);
    s.add_level(n + ".valid", 1, "this lane holds a sample", [&f, q, columns] {
      const G* g = f.peek();
      if (!g) return uint64_t(0);
      if constexpr (requires { g->valid; }) return uint64_t((g->valid >> q) & 1u);
      return uint64_t(-1 + g->pos.g * P + q <= columns);
    }, rate::kPerBeam);
  }
}

// A link between stages (the producer's pipeline registers and slack): its
// FIFO signals and buffer, the oldest group's position and each lane's view.
template <int P, class G>
void add_link(ProbeBuilder& b, const sim::Fifo<G>& f, const FrameSetup& frame, const PositionWidths& w) {
  b.fifo(f);
  add_head(b.signals(), f, w);
  add_lanes<P>(b.signals(), f, frame.pdims[0], w);
}

// The plane of the newest group a FIFO received (its producer's last output).
template <class G>
std::function<int()> newest_plane(const sim::Fifo<G>& f) {
  return [&f] {
    const G* g = f.pushes() ? f.entry(f.pushes() - 1) : nullptr;
    return g ? g->pos.plane : -1;
  };
}

}  // namespace vpsim::hw
