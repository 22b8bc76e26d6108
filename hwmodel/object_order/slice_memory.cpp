#include "hwmodel/object_order/slice_memory.h"

#include <algorithm>
#include <bit>
#include <string>
#include <type_traits>

#include "golden/input/errors.h"
#include "hwmodel/probe_builder.h"

namespace vpsim::hw {

namespace {

// Voxels one burst spans along object axis a (within the volume): the mapper
// packs aligned boxes of voxels into bursts (voxel_mapper.h), so this is the
// first power of two at which burst_of changes, or the whole axis.
int burst_extent(const VoxelMapper& m, int a) {
  std::array<int, 3> p{0, 0, 0};
  int e = 1;
  for (; e < m.dims()[size_t(a)]; e *= 2) {
    p[size_t(a)] = e;
    if (m.burst_of(p[0], p[1], p[2]) != m.burst_of(0, 0, 0)) break;
  }
  return e;
}
}  // namespace

// Four reads per cycle (slices t-1 .. t+2); writes: a burst's words and their
// edge copies can land in one bank in one cycle.
SliceMemory::SliceMemory(const sim::Clock& clock, const FrameSetup& frame, int pipelines, int slots, int groups,
                         int voxel_bits)
    : Unit(clock, "slices"), pipelines_(pipelines), slots_(slots),
      layout_{std::countr_zero(unsigned(pipelines)), groups, frame.pdims[1] + 2},  // beams -1 .. Nj
      banks_(clock, "slices", unsigned(pipelines), size_t(slots) * size_t(frame.pdims[1] + 2) * size_t(groups),
             unsigned(voxel_bits), 4, kWritePorts) {
  VPSIM_CHECK(pipelines > 0 && (pipelines & (pipelines - 1)) == 0 && groups > 0);
}

void SliceMemory::register_stats(sim::Registry& registry) { registry.add(banks_); }

void SliceMemory::register_probes(ProbeBuilder& b) const {
  sim::ProbeSet& s = b.signals();
  const auto& banks = banks_;
  for (int q = 0; q < pipelines_; ++q) {
    const std::string n = banks.bank_name(unsigned(q));
    s.add_increase(n + ".reads", sim::bits_for(4), "voxel reads this cycle (the sequencer's four slices)",
                   [&banks] { return banks.reads(); }, rate::kActivity);
    s.add_increase(n + ".writes", sim::bits_for(kWritePorts), "voxel writes this cycle (the loader)",
                   [&banks, q] { return banks.writes(unsigned(q)); }, rate::kMemory);
  }
  // The sum of the banks' "slices.bank<q>.reads": a row read reads every bank.
  b.counter(banks.name() + ".reads", "voxels", [this] { return uint64_t(pipelines_) * banks_.reads(); });
}

SliceLoader::SliceLoader(const sim::Clock& clock, const FrameSetup& frame, VoxelMemory& memory, SliceMemory& slices,
                         std::vector<int> order, std::vector<Section> sections, int burst_depth)
    : Unit(clock, "loader"), clock_(clock), frame_(frame), memory_(memory), slices_(slices), nk_(frame.pdims[2]), order_(std::move(order)),
      sections_(std::move(sections)) {
  VPSIM_CHECK(int(order_.size()) == nk_ && !sections_.empty() && slices.slots() <= nk_);
  entries_ = int(sections_.size()) * nk_;
  seq_of_.assign(size_t(nk_), -1);
  for (size_t n = 0; n < order_.size(); ++n) seq_of_[size_t(order_[n])] = int(n);
  // Bursts are aligned in object coordinates: object slice k shares bursts
  // with the slices of k / burst_depth.
  auto block_of = [&](int t) { return (frame.flip_k ? nk_ - 1 - t : t) / burst_depth; };
  group_end_.assign(order_.size(), 0);
  for (int n = nk_ - 1; n >= 0; --n) {
    const bool same = n + 1 < nk_ && block_of(order_[size_t(n)]) == block_of(order_[size_t(n + 1)]);
    group_end_[size_t(n)] = same ? group_end_[size_t(n + 1)] : n;
  }
  window_ = slices.groups_per_beam() * slices.pipelines();
  for (const Section& s : sections_) VPSIM_CHECK_EQ(s.columns(slices.pipelines()), window_);
  slot_voxels_ = size_t(window_) * size_t(frame.pdims[1]);
  written_.assign(size_t(slices.slots()) * slot_voxels_, 0);
  // Writes per entry: every column of the window (real voxels and edge
  // copies) in every beam -1 .. Nj, each exactly once.
  remaining_.assign(size_t(entries()), window_ * (frame.pdims[1] + 2));
  completed_at_.assign(size_t(entries()), ~uint64_t(0));
  covers_until_ = sim::ZeroedArray<int>(memory.mapper().bursts());
  issued_for_ = sim::ZeroedArray<int>(memory.mapper().bursts());
  for (int a = 0; a < 2; ++a) burst_step_[size_t(a)] = burst_extent(memory.mapper(), frame.perm[a]);
  // Burst ids number the burst grid in raster order (voxel_mapper.h): one
  // burst along i is a fixed step in id.
  const auto& grid = memory.mapper().grid();
  burst_stride_i_ = frame.perm[0] == 0 ? 1 : frame.perm[0] == 1 ? grid[0] : grid[0] * grid[1];
  if (burst_step_[0] < memory.mapper().dims()[size_t(frame.perm[0])]) {
    std::array<int, 3> p{0, 0, 0};
    p[size_t(frame.perm[0])] = burst_step_[0];
    VPSIM_CHECK_EQ(memory.mapper().burst_of(p[0], p[1], p[2]), memory.mapper().burst_of(0, 0, 0) + burst_stride_i_);
  }
  holder_.assign(size_t(nk_), Holder{});
  const SliceMemory::Layout& m = slices.layout();
  decode_ = {size_t(frame.perm[0]), size_t(frame.perm[1]), size_t(frame.perm[2]), frame.flip_k ? nk_ - 1 : 0,
             frame.flip_k ? -1 : 1, unsigned(frame.pdims[0] - 2), unsigned(frame.pdims[1] - 2), unsigned(window_),
             m.groups, m.lane_bits, slices.pipelines() - 1, {}, {}, 0, 0, 0};
  for (unsigned w = 0; w < kBurstWords; ++w) {  // the layout's word offsets, permuted once
    const VoxelCoord& o = memory.mapper().word_offset(w);
    const int obj[3] = {o.x, o.y, o.z};
    const int t = decode_.t_per_k * obj[decode_.pk];
    int s = 0;
    while (s < decode_.slices && decode_.slice[s].t != t) ++s;
    if (s == decode_.slices) decode_.slice[decode_.slices++] = {t, 0};
    decode_.slice[s].words |= 1u << w;
    decode_.word[w] = {obj[decode_.pi], obj[decode_.pj], s, obj[decode_.pj] * m.groups};
    decode_.span_i = std::max(decode_.span_i, decode_.word[w].i);
    decode_.span_j = std::max(decode_.span_j, decode_.word[w].j);
  }
  next_group_end_ = group_end(0);
  // PendingWrite keeps bank addresses in 32 bits.
  VPSIM_CHECK(uint64_t(slices.slots()) * uint64_t(m.beams) * uint64_t(m.groups) <= UINT32_MAX);
  // A voxel has at most one copy per window column in each of three beams.
  burst_writes_max_ = kBurstWords * size_t(window_) * 3;
  pending_.resize(kWriteBuffer + burst_writes_max_);
}

bool SliceLoader::done() const {
  return allocated_ == entries() && next_request_ == queue_.size() && pending_head_ == pending_end_;
}

// An entry gets a slot as soon as the entry that held it is no longer needed;
// then every burst holding one of its voxels is queued, unless a request that
// already covers this entry is queued or was issued.
void SliceLoader::allocate_next() {
  constexpr int kQueued = 1 << 30;
  while (can_allocate()) {
    const int n = allocated_++;
    next_group_end_ = allocated_ < entries_ ? group_end(allocated_) : 0;
    const int t = order_[size_t(n % nk_)];
    const Section& sec = section_of(n);
    holder_[size_t(t)] = {n, sec.col0, &written_[size_t(slot_of(n)) * slot_voxels_],
                          slices_.layout().address(0, 0, slot_of(n))};
    uint8_t* seen = &written_[size_t(slot_of(n)) * slot_voxels_];
    std::fill(seen, seen + slot_voxels_, 0);
    drop_requested();
    const VoxelMapper& map = memory_.mapper();
    std::array<int, 3> obj{};  // object coordinates of voxel (i, j, t): FrameSetup::object_position
    obj[size_t(frame_.perm[2])] = frame_.flip_k ? nk_ - 1 - t : t;
    // The voxels of the section's columns; the first voxel of each burst in
    // raster order (j, i), which is where a walk over them would meet it first.
    const int step_i = burst_step_[0];
    const int i_lo = std::max(0, sec.col0) / step_i * step_i;
    const int i_hi = std::min(frame_.pdims[0] - 1, sec.col0 + window_ - 1);
    obj[size_t(frame_.perm[0])] = i_lo;
    for (int j = 0; j < frame_.pdims[1]; j += burst_step_[1]) {
      obj[size_t(frame_.perm[1])] = j;
      uint32_t b = map.burst_of(obj[0], obj[1], obj[2]);
      for (int i = i_lo; i <= i_hi; i += step_i, b += burst_stride_i_) {  // the next burst along i
        if (covers_until_[b] > n) continue;
        covers_until_[b] = kQueued;
        queue_.push_back({b, n / nk_});
      }
    }
    ++progress_;
  }
}

// The queue keeps only the bursts not yet requested (each at most once: a
// queued burst is not queued again), not every burst of the frame. Dropping
// the requested prefix once it is at least half the queue moves each burst
// at most once.
void SliceLoader::drop_requested() {
  if (next_request_ < queue_.size() / 2) return;
  queue_.erase(queue_.begin(), queue_.begin() + ptrdiff_t(next_request_));
  next_request_ = 0;
}

void SliceLoader::issue() {
  // In order: a burst waits while its module's request FIFO is full.
  if (next_request_ == queue_.size()) return;
  const auto [b, section] = queue_[next_request_];
  if (!next_fifo_) {  // once per burst; the request carries the location to the memory
    next_location_ = memory_.mapper().location(b);
    next_fifo_ = &memory_.request_fifo(next_location_.module);
  }
  auto& fifo = *next_fifo_;
  if (!fifo.can_push()) return;
  next_fifo_ = nullptr;
  fifo.push({uint64_t(b), b, true, next_location_});
  if (issued_for_[b] == section + 1)
    ++reread_;
  else if (issued_for_[b] > 0)
    ++section_edge_;
  issued_for_[b] = section + 1;
  covers_until_[b] = allocated_;  // every entry with a slot now gets its voxels
  ++requested_;
  ++next_request_;
  ++progress_;
}

// The copies of edge voxel (i, j) of entry n, local column l, within the
// window (columns -1 and Ni .., beams -1 and Nj), the voxel itself included.
SliceLoader::PendingWrite* SliceLoader::store_edge(PendingWrite* out, int i, int j, int l, uint32_t n, int slot,
                                                   uint16_t v) const {
  const int ni = frame_.pdims[0], nj = frame_.pdims[1];
  const SliceMemory::Layout m = slices_.layout();
  const int d_lo = std::max(-l, i == 0 ? -1 : 0), d_hi = std::min(window_ - 1 - l, i == ni - 1 ? window_ : 0);
  const int j_lo = j == 0 ? -1 : j, j_hi = j == nj - 1 ? nj : j;
  for (int jj = j_lo; jj <= j_hi; ++jj)
    for (int d = d_lo; d <= d_hi; ++d)
      *out++ = {uint32_t(m.address(l + d, jj, slot)), v, uint8_t(m.bank(l + d)), n};
  return out;
}

// Drains the write buffer in order, as far as each bank's write ports allow.
void SliceLoader::write_back() {
  if (pending_head_ == pending_end_) return;
  const uint64_t now = clock_.now;
  // Locals: the SRAM's stores would make the compiler reload members.
  const PendingWrite* const first = &pending_[pending_head_];
  const PendingWrite* const end = pending_.data() + pending_end_;
  int* const remaining = remaining_.data();
  uint64_t* const completed_at = completed_at_.data();
  // Up to the first whose bank's ports are taken this cycle.
  const PendingWrite* const w = slices_.write_in_order(first, end, [=](const PendingWrite& p) {
    if (--remaining[p.entry] == 0) completed_at[p.entry] = now;
  });
  if (w == first) return;
  writes_ += uint64_t(w - first);
  ++progress_;
  pending_head_ += size_t(w - first);
  if (pending_head_ == pending_end_) pending_head_ = pending_end_ = 0;
}

// Room for one burst's writes at the buffer's end (accept calls it when the
// end is past kWriteBuffer): move the waiting ones to the front (fewer than
// kWriteBuffer wait whenever a burst is taken).
void SliceLoader::make_room() {
  std::copy(pending_.begin() + ptrdiff_t(pending_head_), pending_.begin() + ptrdiff_t(pending_end_), pending_.begin());
  pending_end_ -= pending_head_;
  pending_head_ = 0;
  VPSIM_CHECK(pending_end_ <= kWriteBuffer);
}

void SliceLoader::accept(const BurstResponse& r) {
  const VoxelMapper::Origin o = memory_.mapper().origin_of(r.burst);
  if (pending_end_ > kWriteBuffer) make_room();  // pending_ has kWriteBuffer + one burst's writes
  PendingWrite* out = &pending_[pending_end_];
  // No copy of decode_: its fields end up on the stack anyway, so reading
  // them from the member costs the same without the copy of its word table.
  const Decode& d = decode_;
  const int lo = allocated_ - slices_.slots();  // entries [lo, allocated_) hold slots
  const int first[3] = {o.first.x, o.first.y, o.first.z};  // word w: (i0, j0, t0) + d.word[w]
  const int i0 = first[d.pi], j0 = first[d.pj], t0 = d.t_of_k0 + d.t_per_k * first[d.pk];
  // Each slice of the burst with a real voxel, once: the one entry of it
  // holding a slot, if any, is its latest (slots <= Nk). The words of slices
  // without one are dropped (read again later). A burst's words of one slice
  // in the window are all on chip or none are (each voxel is in one burst,
  // and all of them are taken at once), so the first one's flag stands for
  // them all: only it is tested and set.
  const unsigned window = d.window;
  struct Take {     // what the words of slice s need of its holder
    size_t row;     // bank address of local column 0 in the burst's first beam
    int l0;         // local column of the burst's first column
    uint32_t entry;
  } takes[kBurstWords];
  unsigned take_words = 0;
  for (int s = 0; s < d.slices; ++s) {
    unsigned words = o.valid & d.slice[s].words;
    if (words == 0) continue;
    const Holder& h = holder_[size_t(t0 + d.slice[s].t)];
    if (h.entry < lo) continue;
    const int l0 = i0 - h.col0;
    while (words != 0 && unsigned(l0 + d.word[std::countr_zero(words)].i) >= window) words &= words - 1;
    if (words == 0) continue;  // all in other sections' columns
    const auto& word = d.word[std::countr_zero(words)];
    uint8_t& seen = h.written[size_t(j0 + word.j) * window + unsigned(l0 + word.i)];
    if (seen) continue;
    seen = 1;
    takes[s] = {h.base + size_t(j0) * size_t(d.groups), l0, uint32_t(h.entry)};
    take_words |= words;
  }
  // Locals: the byte stores below may alias the members, which would be reloaded.
  const int lane_bits = d.lane_bits, lane_mask = d.lane_mask;
  // The per-word loop, without the edge tests when no word of the burst is at an edge.
  auto take = [&](auto interior) {
    for (unsigned valid = take_words; valid != 0; valid &= valid - 1) {
      const unsigned w = unsigned(std::countr_zero(valid));
      const auto& word = d.word[w];
      const Take& t = takes[word.slice];
      const int l = t.l0 + word.i;
      if (unsigned(l) >= window) continue;  // another section's column
      const int i = i0 + word.i, j = j0 + word.j;
      const bool inner = decltype(interior)::value || (unsigned(i - 1) < d.ni_inner && unsigned(j - 1) < d.nj_inner);
      if (inner)  // no edge copies
        *out++ = {uint32_t(t.row + size_t(word.beam + (l >> lane_bits))), r.words[w], uint8_t(l & lane_mask), t.entry};
      else
        out = store_edge(out, i, j, l, t.entry, slot_of(int(t.entry)), r.words[w]);
    }
  };
  if (i0 >= 1 && i0 + d.span_i <= int(d.ni_inner) && j0 >= 1 && j0 + d.span_j <= int(d.nj_inner)) [[likely]]
    take(std::true_type{});
  else
    take(std::false_type{});
  pending_end_ = size_t(out - pending_.data());
  peak_pending_ = std::max<uint64_t>(peak_pending_, pending_end_ - pending_head_);
}

void SliceLoader::tick() {
  if (pending_head_ != pending_end_) write_back();
  // A response is taken only while the write buffer has room for its voxels.
  auto& responses = memory_.response_fifo();
  for (int k = 0; k < 2 && responses.can_pop() && pending_end_ - pending_head_ < kWriteBuffer; ++k) {
    accept(responses.pop());
    ++progress_;
  }
  if (can_allocate()) allocate_next();
  // The common wait, a full FIFO for the next burst, tested here without the call.
  if (next_request_ != queue_.size() && (!next_fifo_ || next_fifo_->can_push())) issue();
}

void SliceLoader::register_stats(sim::Registry& registry) {
  registry.add_unit(name(), [this] { return std::string(done() ? "done" : "loading"); });
  auto& s = registry.stats();
  s.add_counter("loader.bursts_requested", "bursts", "burst reads issued to the voxel memory", &requested_);
  s.add_counter("loader.bursts_reread", "bursts", "bursts read more than once (their voxels had no slot)", &reread_);
  s.add_counter("loader.bursts_section_edge", "bursts",
                "bursts read again for the next section (they hold voxels of both)", &section_edge_);
  s.add_counter("loader.write_buffer.peak_occupancy", "writes", "most voxel writes waiting in the de-skew buffer",
                &peak_pending_);
  s.add_counter("loader.slice_writes", "voxels", "voxel writes into the slice memories, edge copies included",
                &writes_);
}

void SliceLoader::register_probes(ProbeBuilder& b) const {
  sim::ProbeSet& s = b.signals();
  const std::string& n = name();
  const uint64_t slots = uint64_t(slices_.slots());
  // Slice slots holding a slice still needed (entries are in loading order).
  auto used = [this] { return uint64_t(allocated_ - std::min(allocated_, released_)); };
  s.add_level(n + ".slots_used", sim::bits_for(slots), "slice slots holding a slice still needed", used,
              rate::kPerPlane);
  s.add_level(n + ".slices_complete", sim::bits_for(slots), "of those, slices wholly on chip", [this] {
    uint64_t k = 0;
    for (int e = std::max(0, released_); e < allocated_; ++e) k += complete(e);
    return k;
  }, rate::kPerPlane);
  s.add_level(n + ".write_buffer", sim::bits_for(pending_.size()), "voxel writes waiting in the de-skew buffer",
              [this] { return uint64_t(write_buffer()); }, rate::kMemory);
  s.add_level(n + ".request_queue", sim::bits_for(2 * uint64_t(memory_.mapper().bursts())),
              "bursts queued, not yet requested", [this] { return uint64_t(queued_bursts()); }, rate::kMemory);
  s.add_increase(n + ".bursts_requested", 1, "a burst request issued this cycle", [this] { return requested_; },
                 rate::kMemory);
  b.buffer(n + ".slots_used", slots, used);
  b.buffer(n + ".write_buffer", kWriteBuffer, [this] { return uint64_t(write_buffer()); });
  b.counter(n + ".bursts_requested", "bursts", [this] { return requested_; });
  b.counter(n + ".slice_writes", "voxels", [this] { return writes_; });
}

}  // namespace vpsim::hw
