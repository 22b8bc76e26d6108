// SdramConfig: every parameter of the voxel memory, with its default and where the
// default comes from ([S] stated by a source, [R] recalled, [I] inferred, [?] unknown;
// see docs/voxel_memory.md and docs/sources.md). Timings are in
// memory-clock cycles, as in a datasheet; the model converts to pipeline cycles only
// where a request or a response crosses the clock boundary.
#pragma once

#include <cstdint>
#include <string>

namespace vpsim::hw {

// How voxels are placed in the SDRAM (docs/voxel_memory.md draws them).
enum class VoxelLayout {
  Linear,   // x fastest; a burst = 8 consecutive voxel words along x
  Blocked,  // 2x2x2 mini-blocks stored contiguously; a burst = one mini-block
  Skewed,   // mini-blocks, module = (bx + by + bz) mod M, banks skewed likewise (VP500)
};

const char* layout_name(VoxelLayout layout);
// "linear" | "blocked" | "skewed"; anything else is a ConfigError naming memory.layout.
VoxelLayout parse_layout(const std::string& name);

// Every burst carries one 2x2x2 mini-block's worth of voxel words, whatever the layout.
inline constexpr unsigned kBurstWords = 8;

// mem_clock_mhz / pipeline_clock_mhz must lie in [1/kMaxClockRatio, kMaxClockRatio].
inline constexpr uint64_t kMaxClockRatio = 16;

struct SdramConfig {
  VoxelLayout layout = VoxelLayout::Skewed;  // [R/I] VP500 skewed mini-blocks

  // ---- organisation
  unsigned modules = 4;          // [R/I] independent SDRAM modules, one controller each
  unsigned banks = 4;            // [R] banks per module (SDR SDRAM of 1999: 4)
  unsigned row_bytes = 1024;     // [R] row (page) size: 512 columns x 16 bit (x16 part)
  unsigned bus_bits = 16;        // [I] data bus per module: 4 x 16 bit x 133 MHz ~ 1 GB/s
  unsigned burst_length = 8;     // [R] beats per burst: 8 x 16 bit = one mini-block
  unsigned word_bits = 16;       // [S] 8/12-bit voxels each stored in a 16-bit word
  unsigned module_mbytes = 32;   // [I] 128 MB board [S] / 4 modules
  bool ddr = false;              // [I] SDR SDRAM (1999): one beat per memory cycle

  // ---- timing, memory-clock cycles ([R]: PC133 CL3 SDRAM datasheet values)
  unsigned t_rcd = 3;    // ACTIVATE -> READ, same bank (20 ns)
  unsigned t_cl = 3;     // READ -> first data beat (CAS latency)
  unsigned t_rp = 3;     // PRECHARGE -> ACTIVATE, same bank (20 ns)
  unsigned t_ras = 6;    // ACTIVATE -> PRECHARGE, same bank (44 ns)
  unsigned t_rc = 9;     // ACTIVATE -> ACTIVATE, same bank (66 ns)
  unsigned t_rrd = 2;    // ACTIVATE -> ACTIVATE, different banks of a module (15 ns)
  unsigned t_ccd = 1;    // READ -> READ, any banks (besides the data bus being free)
  unsigned t_rfc = 9;    // REFRESH -> ACTIVATE (66 ns)
  unsigned t_refi = 1039;  // a REFRESH every t_refi cycles (64 ms / 8192 rows = 7.8 us);
                           // 0 = no refresh (for analytic tests)

  // ---- clocks
  double mem_clock_mhz = 133.0;       // [?] PC133 parts; VP500's memory clock is unknown
  double pipeline_clock_mhz = 125.0;  // [R] VP500 pipeline clock

  // ---- the interface and the controller's buffers (entries) [?]
  unsigned request_fifo_depth = 4;   // per module, pipeline side
  unsigned queue_depth = 4;          // per module: requests the controller sees at once
  unsigned return_depth = 4;         // per module: reads in flight + data awaiting a slot
  unsigned response_fifo_depth = 16; // the one merged response FIFO

  // Zero latency, infinite bandwidth: each module answers one request per pipeline
  // cycle, visible the next cycle. The compute bound.
  bool ideal = false;

  // Throws ConfigError naming the first bad key ("memory.t_rc: ...").
  void validate() const;

  // ---- derived
  unsigned beat_cycles() const { return ddr ? burst_length / 2 : burst_length; }  // data-bus cycles per burst
  unsigned burst_bytes() const { return kBurstWords * word_bits / 8; }
  unsigned bursts_per_row() const { return row_bytes / burst_bytes(); }
  uint64_t rows_per_bank() const { return (uint64_t(module_mbytes) << 20) / (uint64_t(banks) * row_bytes); }
  // Clock ratio as integers (1 kHz resolution), reduced: mem_ratio memory cycles per
  // pipe_ratio pipeline cycles.
  uint64_t mem_ratio() const;
  uint64_t pipe_ratio() const;
  // Bytes per memory cycle the modules' data buses move at best.
  double peak_bytes_per_mem_cycle() const { return double(modules) * bus_bits / 8.0 * (ddr ? 2 : 1); }
  double peak_bytes_per_pipeline_cycle() const { return peak_bytes_per_mem_cycle() * mem_clock_mhz / pipeline_clock_mhz; }
};

}  // namespace vpsim::hw
