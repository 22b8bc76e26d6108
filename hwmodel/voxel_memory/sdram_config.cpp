#include "hwmodel/voxel_memory/sdram_config.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "hwmodel/config_error.h"

namespace vpsim::hw {

const char* layout_name(VoxelLayout layout) {
  switch (layout) {
    case VoxelLayout::Linear: return "linear";
    case VoxelLayout::Blocked: return "blocked";
    case VoxelLayout::Skewed: return "skewed";
  }
  return "?";
}

VoxelLayout parse_layout(const std::string& name) {
  for (VoxelLayout l : {VoxelLayout::Linear, VoxelLayout::Blocked, VoxelLayout::Skewed})
    if (name == layout_name(l)) return l;
  throw ConfigError("memory.layout", "'" + name + "' is not one of linear, blocked, skewed");
}

namespace {

[[noreturn]] void bad(const char* key, const std::string& problem) {
  throw ConfigError(std::string("memory.") + key, problem);
}

void range(const char* key, uint64_t v, uint64_t lo, uint64_t hi) {
  if (v < lo || v > hi)
    bad(key, std::to_string(v) + " is not in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

bool one_of(unsigned v, std::initializer_list<unsigned> set) {
  for (unsigned s : set)
    if (v == s) return true;
  return false;
}

std::string mhz_text(double mhz) {
  std::ostringstream s;
  s << mhz;
  return s.str();
}

uint64_t khz(const char* key, double mhz) {
  if (!std::isfinite(mhz) || mhz < 0.001 || mhz > 100000.0)
    bad(key, std::to_string(mhz) + " MHz is not in [0.001, 100000]");
  return uint64_t(std::llround(mhz * 1000.0));
}

}  // namespace

uint64_t SdramConfig::mem_ratio() const {
  const uint64_t m = khz("mem_clock_mhz", mem_clock_mhz), p = khz("pipeline_clock_mhz", pipeline_clock_mhz);
  return m / std::gcd(m, p);
}

uint64_t SdramConfig::pipe_ratio() const {
  const uint64_t m = khz("mem_clock_mhz", mem_clock_mhz), p = khz("pipeline_clock_mhz", pipeline_clock_mhz);
  return p / std::gcd(m, p);
}

void SdramConfig::validate() const {
  range("modules", modules, 1, 64);
  range("banks", banks, 1, 32);  // the controller keeps a 32-bit bank mask
  if (!one_of(word_bits, {8, 16})) bad("word_bits", std::to_string(word_bits) + " is not 8 or 16");
  if (!one_of(bus_bits, {8, 16, 32, 64, 128}))
    bad("bus_bits", std::to_string(bus_bits) + " is not one of 8, 16, 32, 64, 128");
  if (!one_of(burst_length, {1, 2, 4, 8, 16}))
    bad("burst_length", std::to_string(burst_length) + " is not one of 1, 2, 4, 8, 16");
  if (burst_length * bus_bits != kBurstWords * word_bits)
    bad("burst_length", "a burst must carry one mini-block: burst_length x bus_bits = " +
                            std::to_string(burst_length * bus_bits) + " bits, need 8 x word_bits = " +
                            std::to_string(kBurstWords * word_bits));
  if (ddr && burst_length < 2) bad("burst_length", "DDR needs an even burst length (got 1)");
  range("row_bytes", row_bytes, burst_bytes(), 65536);
  if (row_bytes % burst_bytes() != 0)
    bad("row_bytes", std::to_string(row_bytes) + " is not a multiple of the burst size " +
                         std::to_string(burst_bytes()) + " bytes");
  range("module_mbytes", module_mbytes, 1, 65536);
  if (rows_per_bank() == 0)
    bad("module_mbytes", "a module of " + std::to_string(module_mbytes) + " MB holds less than one row per bank");

  const uint64_t kMaxT = 100000;
  range("t_rcd", t_rcd, 1, kMaxT);
  range("t_cl", t_cl, 1, kMaxT);
  range("t_rp", t_rp, 1, kMaxT);
  range("t_ras", t_ras, 1, kMaxT);
  range("t_rc", t_rc, 1, kMaxT);
  range("t_rrd", t_rrd, 1, kMaxT);
  range("t_ccd", t_ccd, 1, kMaxT);
  range("t_rfc", t_rfc, 1, kMaxT);
  if (t_rc < t_ras + t_rp)
    bad("t_rc", std::to_string(t_rc) + " < t_ras + t_rp = " + std::to_string(t_ras + t_rp) +
                    " (a row cycle is at least activate-to-precharge plus precharge)");
  // Every refresh interval must leave time for a READ. A refresh starts up
  // to max(tRC, the last burst + one PRECHARGE per bank + tRP) after it is
  // due, and a READ needs tRFC, tRRD and tRCD after it: with tREFI just over
  // tRC + tRFC (the old rule) a module did nothing but ACTIVATE between
  // refreshes for hundreds of cycles (found by a test of fuzz_hw_config's
  // watchdog check).
  const uint64_t late = std::max<uint64_t>(t_rc, uint64_t(beat_cycles()) + banks + t_rp);
  const uint64_t min_refi = late + t_rfc + t_rrd + t_rcd;
  if (t_refi != 0 && t_refi <= min_refi)
    bad("t_refi", std::to_string(t_refi) + " leaves no time for a READ between refreshes (need > max(t_rc, burst + "
                  "banks + t_rp) + t_rfc + t_rrd + t_rcd = " + std::to_string(min_refi) + "; 0 disables refresh)");
  range("t_refi", t_refi, 0, 100000000);

  // The model runs mem/pipe memory cycles per pipeline cycle one by one, and a
  // slow memory makes every wait pipe/mem times longer: both within 16.
  const uint64_t mem = khz("mem_clock_mhz", mem_clock_mhz), pipe = khz("pipeline_clock_mhz", pipeline_clock_mhz);
  if (mem > kMaxClockRatio * pipe || pipe > kMaxClockRatio * mem)
    bad("mem_clock_mhz", mhz_text(mem_clock_mhz) + " MHz against pipeline_clock_mhz " + mhz_text(pipeline_clock_mhz) +
                             " MHz: the ratio must be within 1/" + std::to_string(kMaxClockRatio) + " .. " +
                             std::to_string(kMaxClockRatio));

  range("request_fifo_depth", request_fifo_depth, 1, 1024);
  range("queue_depth", queue_depth, 1, 16);
  range("return_depth", return_depth, 1, 256);
  range("response_fifo_depth", response_fifo_depth, 1, 65536);
}

}  // namespace vpsim::hw
