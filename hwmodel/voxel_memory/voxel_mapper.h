// VoxelMapper: where every voxel lives in the SDRAM, for one layout and one volume size.
//
//   voxel (x, y, z) --burst_of/word_of--> burst id, word 0..7
//   burst id        --location-->         (module, bank, row, column)
//   burst id        --voxels_of-->        the 8 voxel coordinates it holds
//
// Burst ids number the burst grid in raster order (x fastest). The grid is the volume
// rounded up to whole bursts: 8 x 1 x 1 voxels (linear) or 2 x 2 x 2 (blocked, skewed).
// Words of a burst outside the volume are padding: they hold 0 in memory and
// voxels_of() marks them invalid, so they are never delivered as real voxels.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "hwmodel/voxel_memory/sdram_config.h"

namespace vpsim::hw {

// n / d and n % d for a fixed divisor without a divide instruction: with
// c = ceil(2^64 / d), n / d = floor(c * n / 2^64) for every 32-bit n (Lemire, Kaser
// and Kurz, "Faster remainder by direct computation", 2019). Decoding a burst id
// takes several divisions by volume-dependent numbers, once per request.
class FastDiv {
 public:
  explicit FastDiv(uint32_t d = 1) : d_(d), c_(d > 1 ? ~uint64_t(0) / d + 1 : 0) {}
  uint32_t div(uint32_t n) const {
    return d_ == 1 ? n : uint32_t((static_cast<unsigned __int128>(c_) * n) >> 64);
  }
  uint32_t mod(uint32_t n) const { return n - div(n) * d_; }
  uint32_t divisor() const { return d_; }

 private:
  uint32_t d_;
  uint64_t c_;
};

struct VoxelCoord {
  int x, y, z;
  bool operator==(const VoxelCoord&) const = default;
};

// The voxels of one burst, word w at at[w]; bit w of `valid` is clear for padding
// words (their coordinates lie outside the volume).
struct BurstVoxels {
  std::array<VoxelCoord, kBurstWords> at;
  uint8_t valid;
};

struct BurstLocation {
  uint32_t module, bank, row;
  uint32_t column;  // SDRAM column address of the burst's first beat (a multiple of burst_length)
  bool operator==(const BurstLocation&) const = default;
};

struct VoxelAddress {
  BurstLocation location;
  uint32_t word;  // 0..7 within the burst
};

class VoxelMapper {
 public:
  // Throws ConfigError ("memory.module_mbytes") if the volume does not fit a module.
  // `config` must be valid (SdramConfig::validate()).
  VoxelMapper(const SdramConfig& config, std::array<int, 3> dims);

  uint32_t bursts() const { return bursts_; }                // ids 0 .. bursts()-1
  const std::array<uint32_t, 3>& grid() const { return grid_; }  // bursts along x, y, z
  const std::array<int, 3>& dims() const { return dims_; }

  uint32_t burst_of(int x, int y, int z) const {
    return (uint32_t(x) >> shift_[0]) + grid_[0] * ((uint32_t(y) >> shift_[1]) + grid_[1] * (uint32_t(z) >> shift_[2]));
  }
  uint32_t word_of(int x, int y, int z) const {
    if (layout_ == VoxelLayout::Linear) return uint32_t(x) & (kBurstWords - 1);
    return uint32_t(x & 1) | uint32_t(y & 1) << 1 | uint32_t(z & 1) << 2;
  }
  // The burst's first voxel and its valid bits: word w holds first + word_offset(w)
  // (once per response; voxels_of without spelling out the eight coordinates).
  struct Origin {
    VoxelCoord first;
    uint8_t valid;
  };
  Origin origin_of(uint32_t burst) const {
    const uint32_t yz = gx_div_.div(burst), gx = burst - yz * grid_[0];
    const uint32_t gz = gy_div_.div(yz), gy = yz - gz * grid_[1];
    const VoxelCoord first{int(gx << shift_[0]), int(gy << shift_[1]), int(gz << shift_[2])};
    return {first, gx < full_[0] && gy < full_[1] && gz < full_[2] ? uint8_t(0xff) : edge_valid(first)};
  }
  const VoxelCoord& word_offset(unsigned w) const { return offset_[w]; }  // the same for every burst
  BurstVoxels voxels_of(uint32_t burst) const {
    const Origin o = origin_of(burst);
    BurstVoxels v;
    for (unsigned w = 0; w < kBurstWords; ++w)
      v.at[w] = {o.first.x + offset_[w].x, o.first.y + offset_[w].y, o.first.z + offset_[w].z};
    v.valid = o.valid;
    return v;
  }
  BurstLocation location(uint32_t burst) const;
  VoxelAddress address_of(int x, int y, int z) const {
    return {location(burst_of(x, y, z)), word_of(x, y, z)};
  }

  // Module-local storage slot (one burst) of a location: bank-major, then row, column.
  uint32_t slot(const BurstLocation& l) const {
    return (l.bank * rows_used_ + l.row) * bursts_per_row_ + l.column / burst_length_;
  }
  uint32_t slots_per_module() const { return banks_ * rows_used_ * bursts_per_row_; }
  uint32_t rows_used() const { return rows_used_; }  // rows per bank that hold voxels

 private:
  uint8_t edge_valid(VoxelCoord first) const;  // the valid bits of a burst at the volume's edge

  VoxelLayout layout_;
  std::array<int, 3> dims_;
  std::array<uint32_t, 3> shift_;  // log2 of the voxels per burst along x, y, z
  std::array<uint32_t, 3> grid_;  // bursts along x, y, z
  uint32_t bursts_;
  uint32_t banks_, burst_length_, bursts_per_row_, rows_used_;
  std::array<VoxelCoord, kBurstWords> offset_;  // word w's voxel relative to the burst's first
  std::array<uint32_t, 3> full_;  // bursts along x, y, z that lie wholly inside the volume
  uint32_t bank_stride_;  // skewed: bank-local index stride of one step in y (= ceil(ceil(gx/M)/banks))
  FastDiv modules_div_, banks_div_, row_div_, gx_div_, gy_div_;
  // Skewed: each axis' share of the module, the bank (each below M and B, summed
  // mod M and mod B) and the bank-local index (summed), by block coordinate; empty
  // for the other layouts and for grids too long to tabulate.
  struct SkewPart {
    uint32_t module, bank, n;
  };
  std::array<std::vector<SkewPart>, 3> skew_;
};

}  // namespace vpsim::hw
