// Compositing: the ray states of the rays the current section's plane
// touches, in an SRAM (the compositing buffer); each sample is composited into
// its ray's state by the golden's steps.
//
// The buffer is toroidal: ray (u, v) lives in entry (u mod Cw, v mod Ch) with
// Cw = the section's output columns + 1 and Ch = Nj + 1, so the rays of two
// consecutive planes (shifted by at most one column and beam) never collide.
// When a plane starts, the rays leaving the window are queued for the mover,
// which works beside the compositing (its own SRAM port; all P when the
// compositor idles), in order:
//   - a ray leaving through the section's far edge goes to the section memory
//     (off chip, a FIFO, `section_memory_bits` per cycle) and is read back, in
//     the same order, when the next section's window reaches it;
//   - any other ray leaving (out of the volume, or after the section's last
//     plane) is finished into the base-plane memory.
// A sample whose entry still waits for a move (the old ray not yet out, or its
// own state not yet back from the section memory) holds its group.
// Rays entering the window otherwise start from the initial state, which is
// what every entry holds once its ray has left. The base-plane memory starts
// cleared to the finished initial state (the host clears it, as it would a
// frame buffer), so rays that never meet the volume need no write.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "golden/frame/image.h"
#include "golden/arith/sample_ops.h"
#include "hwmodel/object_order/groups.h"
#include "hwmodel/object_order/sections.h"
#include "hwmodel/object_order/stage.h"
#include "sim/sram.h"

namespace vpsim::hw {

struct CompositorConfig {
  int section_memory_bits = 64;        // off-chip section memory transfer, bits per cycle
  uint64_t section_memory_states = 0;  // its capacity in ray states; 0 = as many as the frame needs
};

template <int P>  // lanes (hwmodel/object_order/groups.h); instantiated in compositing.cpp for every P of kLaneCounts
class Compositor final : public Stage {
 public:
  // `planes`: the planes of every section in processing order. Throws
  // ConfigError if the section memory cannot hold what the frame needs.
  Compositor(const sim::Clock& clock, const FrameSetup& frame, const std::vector<Section>& sections,
             const std::vector<int>& planes, const CompositorConfig& config, sim::Fifo<ShadedGroup<P>>& in);
  // Flattened: the lane loop, with its Sram accesses and the golden's
  // per-sample steps, inline (the rare paths stay calls: noinline below).
  [[gnu::flatten]] void tick();
  bool done() const { return finished_; }
  const Image& base_plane() const { return base_; }
  bool finishing() const { return finishing_; }  // for traces: the last section's rays are being finished
  const sim::Sram<ops::RayState>& states() const { return states_; }
  uint64_t composites = 0, samples = 0;
  uint64_t move_waits = 0;          // cycles a group waited for the mover
  uint64_t moves = 0;               // rays moved (finished, to or from the section memory)
  // Named as their stats (register_stats): ray states to and from the section memory,
  // finished rays into the base-plane memory, the most states the section memory held
  // and the same from the geometry before the run.
  uint64_t section_memory_writes = 0, section_memory_reads = 0;
  uint64_t pixels_written = 0;
  uint64_t section_memory_peak_states = 0, section_memory_needed_states = 0;
  // Its counters ("compositing.*", "section_memory.*") and the ray-state SRAM.
  void register_stats(sim::Registry& registry) override;
  void register_probes(ProbeBuilder& probes) const override;
  // Ray moves are progress too (a slow section memory).
  void progress_counters(std::vector<const uint64_t*>& out) const override {
    Stage::progress_counters(out);
    out.push_back(&moves);
  }

 private:
  struct Window {  // the rays of one plane of one section: u in [u0, u1], v in [v0, v1]
    int u0 = 0, u1 = -1, v0 = 0, v1 = -1;
    bool has(int u, int v) const { return u >= u0 && u <= u1 && v >= v0 && v <= v1; }
  };
  enum class Move : uint8_t { Finish, Spill, Fill };
  struct Op {
    Move move;
    int u, v;
    uint32_t slot;  // slot(u, v), computed once when queued
  };
  // Which of the golden's per-sample paths the frame takes: decided once, so
  // the lane loop carries no per-lane mode dispatch.
  enum class Kind : uint8_t { Value, Alpha, Preintegrated };
  static constexpr uint32_t kLaneMask = (1u << P) - 1;  // the valid bits of a group's lanes
  struct Lanes {  // where a group's lanes go: lane q holds ray `tag + (q << 32)` in entry row + column[q]
    const uint32_t* column;
    size_t row;
    uint64_t tag;
  };
  Window window_of(int section, int plane) const;
  [[gnu::noinline]] void start_plane(int section, int plane);  // the group's plane is new: queue the rays that leave
  [[gnu::noinline]] void plan_transition(const Window& from, const Window* to, bool last_section);
  [[gnu::noinline]] void move(int budget);  // one cycle of the mover: up to `budget` moves, in order
  [[gnu::always_inline]] Lanes lanes_of(const GroupPos& pos) {
    if (pos.j != beam_) {  // a new beam: its row and lane 0's ray
      beam_ = pos.j;
      beam_row_ = size_t(wrap(origin_v_ + pos.j, ch_)) * size_t(cw_);
      beam_tag_ = tag(origin_u_, origin_v_ + pos.j);
    }
    const int i = pos.g * P;  // the group's first lane in the section
    if (size_t(unsigned(i)) + P > columns_.size()) bad_group(pos);
    return {columns_.data() + i, beam_row_, beam_tag_ + (uint64_t(uint32_t(i)) << 32)};
  }
  bool ready(const ShadedGroup<P>& g, const Lanes& l) const;  // no lane's entry waits for a move
  void composite(const ShadedGroup<P>& g, const Lanes& l);  // the lanes' samples into their rays
  template <Kind K>
  void composite_lanes(const ShadedGroup<P>& g, const Lanes& l);
  [[gnu::noinline]] void mark_written(const ShadedGroup<P>& g, const Lanes& l);
  [[gnu::cold, gnu::noinline]] void claim(size_t s, uint64_t t);
  [[noreturn, gnu::cold, gnu::noinline]] static void bad_group(const GroupPos& pos);
  // The ring's entry i states after the oldest (i <= its size).
  size_t section_entry(size_t i) const {
    const size_t k = section_head_ + i;
    return k < section_memory_.size() ? k : k - section_memory_.size();
  }
  size_t slot(int u, int v) const { return size_t(wrap(v, ch_)) * size_t(cw_) + size_t(wrap(u, cw_)); }
  // x mod m in [0, m) (m > 0), without a division when x is within one m of it.
  static int wrap(int x, int m) {
    if (x >= m)
      x -= m;
    else if (x < 0)
      x += m;
    if (unsigned(x) < unsigned(m)) return x;
    x %= m;
    return x < 0 ? x + m : x;
  }
  // A ray's id: u and v offset by 2^30, so tag(u + q, v) == tag(u, v) + (q << 32) in 64-bit arithmetic.
  static uint64_t tag(int u, int v) { return uint64_t(uint32_t(u + (1 << 30))) << 32 | uint32_t(v + (1 << 30)); }
  // Inlined, so the ray state stays in registers from the SRAM read to the write.
  template <Kind K>
  [[gnu::always_inline]] inline void update(ops::RayState& r, const ShadedGroup<P>& g, int q,
                                            const ops::Blend& blend) const;

  const sim::Clock& clock_;
  const FrameSetup& frame_;
  const std::vector<Section>& sections_;
  sim::Fifo<ShadedGroup<P>>& in_;
  int last_plane_;
  CompositorConfig config_;
  int state_bits_;  // one ray state, in the frame's number formats
  int cw_ = 1, ch_ = 1;
  Kind kind_;
  ops::Blend blend_;
  PlaneRegisters registers_;
  // The plane's ray of lane 0 of group 0 at beam 0; per lane of the section
  // (group * P + lane) the column of its ray's entries; the last beam's row
  // and ray of lane 0.
  int origin_u_ = 0, origin_v_ = 0;
  std::vector<uint32_t> columns_;
  int beam_ = 0;
  size_t beam_row_ = 0;
  uint64_t beam_tag_ = 0;
  sim::Sram<ops::RayState> states_;
  // Which ray each entry holds, 0: none (its state is the initial one).
  // Hardware keeps one valid bit per entry; the ray's id is the model's
  // check that the addressing never lets two rays share an entry.
  std::vector<uint64_t> tags_;
  std::vector<uint16_t> pending_;  // per entry: queued moves that concern it
  // Per entry: the last cycle it was written. A write lands the next cycle,
  // so the mover leaves an entry written this cycle for the next one. The
  // mover's own writes set it; the lanes' only where the mover can meet them
  // (mark_written).
  std::vector<uint64_t> written_at_;
  // Off chip, a FIFO: a ring of section_memory_needed_states states (the most it
  // ever holds), so a frame's spills reuse its space.
  std::vector<ops::RayState> section_memory_;
  size_t section_head_ = 0, section_held_ = 0;  // the oldest state, and how many
  Image base_;
  std::vector<Op> ops_;  // the mover's queue
  size_t next_op_ = 0;
  int64_t port_bits_ = 0;  // section-memory transfer budget carried between cycles
  int section_ = -1, plane_ = -1;  // the window the buffer holds
  Window window_;
  bool finishing_ = false, finished_ = false;
};

}  // namespace vpsim::hw
