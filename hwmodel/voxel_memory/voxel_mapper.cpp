#include "hwmodel/voxel_memory/voxel_mapper.h"

#include <string>

#include "golden/input/errors.h"
#include "hwmodel/config_error.h"

namespace vpsim::hw {

namespace {
uint64_t ceil_div(uint64_t a, uint64_t b) { return (a + b - 1) / b; }
// (a + b + c) mod m for a, b, c < m.
uint32_t sum_mod(uint32_t s, uint32_t m) {
  if (s >= m) s -= m;
  if (s >= m) s -= m;
  return s;
}
}  // namespace

VoxelMapper::VoxelMapper(const SdramConfig& c, std::array<int, 3> dims)
    : layout_(c.layout), dims_(dims), banks_(c.banks), burst_length_(c.burst_length),
      bursts_per_row_(c.bursts_per_row()) {
  for (int d : dims) VPSIM_CHECK(d >= 1 && d <= (1 << 24));
  shift_ = layout_ == VoxelLayout::Linear ? std::array<uint32_t, 3>{3, 0, 0} : std::array<uint32_t, 3>{1, 1, 1};
  uint64_t total = 1;
  for (int i = 0; i < 3; ++i) {
    grid_[i] = uint32_t(ceil_div(uint64_t(dims[i]), uint64_t(1) << shift_[i]));
    total *= grid_[i];
  }
  const std::string what = "a " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                           std::to_string(dims[2]) + " volume in the " + layout_name(layout_) + " layout";
  if (total > UINT32_MAX) throw ConfigError("memory.layout", what + " has more than 2^32 bursts");
  bursts_ = uint32_t(total);

  // Bursts per bank (bank-local indices 0 .. bank_slots-1).
  uint64_t bank_slots;
  if (layout_ == VoxelLayout::Skewed) {
    bank_stride_ = uint32_t(ceil_div(ceil_div(grid_[0], c.modules), c.banks));
    bank_slots = uint64_t(bank_stride_) * grid_[1] * grid_[2];
  } else {
    bank_stride_ = 0;
    bank_slots = ceil_div(ceil_div(total, c.modules), c.banks);
  }
  const uint64_t rows = ceil_div(bank_slots, bursts_per_row_);
  if (rows > c.rows_per_bank() || rows * c.banks * bursts_per_row_ > UINT32_MAX)
    throw ConfigError("memory.module_mbytes",
                      what + " needs " + std::to_string(rows) + " rows of " + std::to_string(c.row_bytes) +
                          " bytes per bank (" + std::to_string(ceil_div(rows * c.banks * c.row_bytes, 1 << 20)) +
                          " MB per module); a " + std::to_string(c.module_mbytes) + " MB module has " +
                          std::to_string(c.rows_per_bank()));
  rows_used_ = uint32_t(rows);

  modules_div_ = FastDiv(c.modules);
  banks_div_ = FastDiv(c.banks);
  row_div_ = FastDiv(bursts_per_row_);
  gx_div_ = FastDiv(grid_[0]);
  gy_div_ = FastDiv(grid_[1]);
  for (uint32_t w = 0; w < kBurstWords; ++w)
    offset_[w] = layout_ == VoxelLayout::Linear ? VoxelCoord{int(w), 0, 0}
                                                : VoxelCoord{int(w & 1), int(w >> 1 & 1), int(w >> 2)};
  for (int i = 0; i < 3; ++i) full_[i] = uint32_t(dims[i]) >> shift_[i];
  // The skew's module and bank are sums over the axes and the bank-local index is
  // one too, so three small tables replace the per-request divisions.
  if (layout_ == VoxelLayout::Skewed && uint64_t(grid_[0]) + grid_[1] + grid_[2] <= (1u << 20)) {
    const uint32_t stride[3] = {0, bank_stride_, bank_stride_ * grid_[1]};
    for (int i = 0; i < 3; ++i) {
      skew_[size_t(i)].resize(grid_[size_t(i)]);
      for (uint32_t g = 0; g < grid_[size_t(i)]; ++g) {
        const uint32_t q = modules_div_.div(g);  // x: qx; y, z: the axis' share of the bank skew
        skew_[size_t(i)][g] = {modules_div_.mod(g), banks_div_.mod(q), i == 0 ? banks_div_.div(q) : stride[i] * g};
      }
    }
  }
}

BurstLocation VoxelMapper::location(uint32_t b) const {
  uint32_t module, bank, n;  // n: index of the burst within its bank
  if (layout_ == VoxelLayout::Skewed) {
    const uint32_t yz = gx_div_.div(b), gx = b - yz * grid_[0];
    const uint32_t gz = gy_div_.div(yz), gy = yz - gz * grid_[1];
    if (!skew_[0].empty()) {  // the tables below, summed
      const SkewPart &px = skew_[0][gx], &py = skew_[1][gy], &pz = skew_[2][gz];
      const uint32_t nb = px.n + py.n + pz.n, row = row_div_.div(nb);
      return {sum_mod(px.module + py.module + pz.module, modules_div_.divisor()),
              sum_mod(px.bank + py.bank + pz.bank, banks_), row, (nb - row * bursts_per_row_) * burst_length_};
    }
    // Module: the VP500 skew. Stepping one block along any axis moves to the next module.
    module = modules_div_.mod(gx + gy + gz);
    // Within module m, block (gx, gy, gz) is the qx-th of its x-row (one in M along x
    // belongs to m). The same skew again over (qx, gy/M, gz/M) picks the bank, so the
    // module's successive blocks along any axis land in successive banks.
    const uint32_t qx = modules_div_.div(gx);
    bank = banks_div_.mod(qx + modules_div_.div(gy) + modules_div_.div(gz));
    n = banks_div_.div(qx) + bank_stride_ * (gy + grid_[1] * gz);
  } else {
    // Interleave bursts over modules, then banks, in id order: streaming along x spreads
    // well; along y or z it may revisit one module (the problem the skew solves).
    module = modules_div_.mod(b);
    const uint32_t l = modules_div_.div(b);
    bank = banks_div_.mod(l);
    n = banks_div_.div(l);
  }
  const uint32_t row = row_div_.div(n);
  return {module, bank, row, (n - row * bursts_per_row_) * burst_length_};
}

uint8_t VoxelMapper::edge_valid(VoxelCoord first) const {
  uint8_t valid = 0;
  for (unsigned w = 0; w < kBurstWords; ++w)
    if (first.x + offset_[w].x < dims_[0] && first.y + offset_[w].y < dims_[1] && first.z + offset_[w].z < dims_[2])
      valid |= uint8_t(1u << w);
  return valid;
}

}  // namespace vpsim::hw
