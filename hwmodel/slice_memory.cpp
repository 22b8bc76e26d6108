#include "hwmodel/slice_memory.h"

#include <algorithm>
#include <bit>
#include <string>

#include "golden/errors.h"

namespace vpsim::hw {

namespace {
constexpr int kMaxBanks = 16;
constexpr size_t kWriteBuffer = 64;  // entries of the de-skew write buffer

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

SliceMemory::SliceMemory(const sim::Clock& clock, const FrameSetup& frame, int pipelines, int slots,
                         int voxel_bits)
    : pipelines_(pipelines), lane_bits_(std::countr_zero(unsigned(pipelines))), slots_(slots) {
  VPSIM_CHECK(pipelines > 0 && (pipelines & (pipelines - 1)) == 0);
  groups_ = (frame.pdims[0] + 2 + pipelines - 1) / pipelines;  // columns -1 .. Ni, padded
  beams_ = frame.pdims[1] + 2;                                  // beams -1 .. Nj
  for (int t = 0; t < frame.pdims[2]; ++t) slot_of_.push_back(t % slots);
  const size_t entries = size_t(slots) * size_t(beams_) * size_t(groups_);
  // Four reads per cycle (slices t-1 .. t+2); writes: a burst's words and their
  // edge copies can land in one bank in one cycle.
  for (int q = 0; q < pipelines; ++q)
    banks_.push_back(std::make_unique<sim::Sram<uint16_t>>(clock, "slices.bank" + std::to_string(q), entries,
                                                           unsigned(voxel_bits), 4, kWritePorts));
}

uint64_t SliceMemory::storage_bits() const {
  uint64_t bits = 0;
  for (const auto& b : banks_) bits += b->storage_bits();
  return bits;
}

void SliceMemory::register_stats(sim::Registry& registry) {
  for (auto& b : banks_) registry.add(*b);
}

SliceLoader::SliceLoader(const sim::Clock& clock, const FrameSetup& frame, VoxelMemory& memory, SliceMemory& slices,
                         std::vector<int> order, int burst_depth)
    : clock_(clock), frame_(frame), memory_(memory), slices_(slices), order_(std::move(order)) {
  const int nk = frame.pdims[2];
  seq_of_.assign(size_t(nk), -1);
  for (size_t n = 0; n < order_.size(); ++n) seq_of_[size_t(order_[n])] = int(n);
  // Bursts are aligned in object coordinates: object slice k shares bursts
  // with the slices of k / burst_depth.
  auto block_of = [&](int t) { return (frame.flip_k ? nk - 1 - t : t) / burst_depth; };
  group_end_.assign(order_.size(), 0);
  for (int n = int(order_.size()) - 1; n >= 0; --n) {
    const bool same = n + 1 < int(order_.size()) && block_of(order_[size_t(n)]) == block_of(order_[size_t(n + 1)]);
    group_end_[size_t(n)] = same ? group_end_[size_t(n + 1)] : n;
  }
  slice_voxels_ = size_t(frame.pdims[0]) * size_t(frame.pdims[1]);
  written_.assign(size_t(slices.slots()) * slice_voxels_, 0);
  // Writes per slice: every voxel once, plus the copies of the edge columns and beams.
  const int copies_i = slices.groups_per_beam() * slices.pipelines() - frame.pdims[0];  // -1 and the padding
  remaining_.assign(size_t(nk), (frame.pdims[0] + copies_i) * (frame.pdims[1] + 2));
  completed_at_.assign(size_t(nk), ~uint64_t(0));
  covers_until_.assign(memory.mapper().bursts(), -1);
  ever_issued_.assign(memory.mapper().bursts(), 0);
  queue_.reserve(memory.mapper().bursts());  // each burst once, unless too few slots
  for (int a = 0; a < 2; ++a) burst_step_[size_t(a)] = burst_extent(memory.mapper(), frame.perm[a]);
}

bool SliceLoader::complete(int t) const { return completed_at_[size_t(t)] < clock_.now; }

bool SliceLoader::done() const {
  return allocated_ == int(order_.size()) && next_request_ == queue_.size() && pending_head_ == pending_.size();
}

// A slice gets a slot as soon as the slice that held it is no longer needed;
// then every burst holding one of its voxels is queued, unless a request that
// already covers this slice is queued or was issued.
void SliceLoader::allocate_next() {
  constexpr int kQueued = 1 << 30;
  while (allocated_ < int(order_.size()) && allocated_ - slices_.slots() < released_ &&
         (group_end_[size_t(allocated_)] - slices_.slots() < released_ ||  // the whole group fits
          allocated_ <= released_ + 3)) {  // or the current plane needs it: take what fits (re-reads)
    const int n = allocated_++;
    const int t = order_[size_t(n)];
    uint8_t* seen = &written_[size_t(slices_.slot_of(t)) * slice_voxels_];
    std::fill(seen, seen + slice_voxels_, 0);
    const VoxelMapper& map = memory_.mapper();
    std::array<int, 3> obj{};  // object coordinates of voxel (i, j, t): FrameSetup::object_position
    obj[size_t(frame_.perm[2])] = frame_.flip_k ? frame_.pdims[2] - 1 - t : t;
    // The first voxel of each burst in raster order (j, i), which is where a
    // walk over every voxel of the slice would meet that burst first.
    for (int j = 0; j < frame_.pdims[1]; j += burst_step_[1])
      for (int i = 0; i < frame_.pdims[0]; i += burst_step_[0]) {
        obj[size_t(frame_.perm[1])] = j;
        obj[size_t(frame_.perm[0])] = i;
        const uint32_t b = map.burst_of(obj[0], obj[1], obj[2]);
        if (covers_until_[b] > n) continue;
        covers_until_[b] = kQueued;
        queue_.push_back(b);
      }
    progress_ = true;
  }
}

void SliceLoader::issue() {
  // In order: a burst waits while its module's request FIFO is full.
  if (next_request_ == queue_.size()) return;
  const uint32_t b = queue_[next_request_];
  if (next_module_ < 0) next_module_ = int(memory_.mapper().location(b).module);  // once per burst
  auto& fifo = memory_.request_fifo(unsigned(next_module_));
  if (!fifo.can_push()) return;
  next_module_ = -1;
  fifo.push({uint64_t(b), b});
  if (ever_issued_[b]) ++reread_;
  ever_issued_[b] = 1;
  covers_until_[b] = allocated_;  // every slice with a slot now gets its voxels
  ++requested_;
  ++next_request_;
  progress_ = true;
}

void SliceLoader::store(int i, int j, int t, uint16_t v) {
  const int ni = frame_.pdims[0], nj = frame_.pdims[1];
  // The voxel and its edge copies: columns -1 and Ni .. (padding), beams -1 and Nj.
  const int last_column = slices_.groups_per_beam() * slices_.pipelines() - 2;
  const int i_lo = i == 0 ? -1 : i, i_hi = i == ni - 1 ? last_column : i;
  const int j_lo = j == 0 ? -1 : j, j_hi = j == nj - 1 ? nj : j;
  for (int jj = j_lo; jj <= j_hi; ++jj)
    for (int ii = i_lo; ii <= i_hi; ++ii) pending_.push_back({ii, jj, t, v});
  peak_pending_ = std::max<uint64_t>(peak_pending_, pending_.size() - pending_head_);
}

// Drains the write buffer in order, as far as each bank's write ports allow.
void SliceLoader::write_back() {
  unsigned used[kMaxBanks] = {};
  while (pending_head_ < pending_.size()) {
    const PendingWrite& w = pending_[pending_head_];
    unsigned& n = used[slices_.bank_of(w.i)];
    if (n == SliceMemory::kWritePorts) break;
    ++n;
    slices_.write(w.i, w.j, w.t, w.v);
    ++writes_;
    if (--remaining_[size_t(w.t)] == 0) completed_at_[size_t(w.t)] = clock_.now;
    ++pending_head_;
    progress_ = true;
  }
  if (pending_head_ == pending_.size()) {
    pending_.clear();
    pending_head_ = 0;
  }
}

void SliceLoader::accept(const BurstResponse& r) {
  const BurstVoxels bv = memory_.mapper().voxels_of(r.burst);
  const int ni = frame_.pdims[0];
  for (unsigned w = 0; w < kBurstWords; ++w) {
    if (!((bv.valid >> w) & 1u)) continue;
    const std::array<int, 3> obj{bv.at[w].x, bv.at[w].y, bv.at[w].z};
    const int i = obj[size_t(frame_.perm[0])], j = obj[size_t(frame_.perm[1])], k = obj[size_t(frame_.perm[2])];
    const int t = frame_.flip_k ? frame_.pdims[2] - 1 - k : k;
    const int n = seq_of_[size_t(t)];
    if (n >= allocated_ || n < allocated_ - slices_.slots()) continue;  // no slot: read again later
    uint8_t& seen = written_[size_t(slices_.slot_of(t)) * slice_voxels_ + size_t(j) * size_t(ni) + size_t(i)];
    if (seen) continue;
    seen = 1;
    store(i, j, t, r.words[w]);
  }
}

void SliceLoader::tick() {
  write_back();
  // A response is taken only while the write buffer has room for its voxels.
  auto& responses = memory_.response_fifo();
  for (int k = 0; k < 2 && responses.can_pop() && pending_.size() - pending_head_ < kWriteBuffer; ++k) {
    accept(responses.pop());
    progress_ = true;
  }
  allocate_next();
  issue();
}

void SliceLoader::register_stats(sim::Registry& registry) {
  auto& s = registry.stats();
  s.add_counter("loader.bursts_requested", "bursts", "burst reads issued to the voxel memory", &requested_);
  s.add_counter("loader.bursts_reread", "bursts", "bursts read more than once (their voxels had no slot)", &reread_);
  s.add_counter("loader.write_buffer_peak", "writes", "most voxel writes waiting in the de-skew buffer",
                &peak_pending_);
  s.add_counter("loader.slice_writes", "voxels", "voxel writes into the slice memories, edge copies included",
                &writes_);
}

}  // namespace vpsim::hw
