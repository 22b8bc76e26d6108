// The voxel memory (hwmodel/voxel_memory): config validation, the layouts' mapping
// (bijection, skew), analytic timing (unloaded latency, row hit, row miss, bank
// parallelism, clock-domain crossing, refresh), peak and sustained bandwidth,
// bit-exact data for every layout, back-pressure, stall injection, ideal memory.
// The formulas are written out here independently of the model; docs/voxel_memory.md
// derives them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "golden/volumes/volume.h"
#include "hwmodel/config_error.h"
#include "hwmodel/voxel_memory/sdram_config.h"
#include "hwmodel/voxel_memory/voxel_mapper.h"
#include "hwmodel/voxel_memory/voxel_memory.h"
#include "sim/clock.h"
#include "sim/error.h"
#include "sim/registry.h"
#include "sim/stats.h"

namespace vpsim::hw {
namespace {

constexpr VoxelLayout kLayouts[] = {VoxelLayout::Linear, VoxelLayout::Blocked, VoxelLayout::Skewed};

// Voxel values from a hash of the position, so a wrong voxel shows.
Volume make_volume(std::array<int, 3> dims, int bits = 12) {
  Volume v;
  v.dims = dims;
  v.bits = bits;
  v.voxels.resize(v.voxel_count());
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x) {
        uint32_t h = uint32_t(x) * 73856093u ^ uint32_t(y) * 19349663u ^ uint32_t(z) * 83492791u;
        h ^= h >> 13;
        v.voxels[v.index(x, y, z)] = uint16_t(h & v.max_value());
      }
  return v;
}

// Equal clocks and no refresh: the analytic timing tests count memory cycles = pipeline cycles.
SdramConfig analytic_config(VoxelLayout layout = VoxelLayout::Linear) {
  SdramConfig c;
  c.layout = layout;
  c.mem_clock_mhz = 125.0;
  c.pipeline_clock_mhz = 125.0;
  c.t_refi = 0;
  return c;
}

struct Rig {
  sim::Clock clock;
  VoxelMemory mem;
  Rig(const SdramConfig& c, const Volume& v) : mem(clock, c, v) {}
  void step() {
    mem.tick();
    ++clock.now;
  }
  // Pushes a request now (the consumer's side of this cycle), then steps.
  void request(uint32_t burst, uint64_t tag = 0) {
    mem.request_fifo(mem.mapper().location(burst).module).push({tag, burst});
  }
  // Steps until a response is visible; returns the cycle it became visible.
  uint64_t wait_response(BurstResponse* out = nullptr) {
    for (int i = 0; i < 100000 && !mem.response_fifo().can_pop(); ++i) step();
    EXPECT_TRUE(mem.response_fifo().can_pop());
    const uint64_t t = clock.now;
    if (mem.response_fifo().can_pop()) {
      BurstResponse r = mem.response_fifo().pop();
      if (out) *out = r;
    }
    return t;
  }
};

// First burst (by id) satisfying pred.
uint32_t find_burst(const VoxelMapper& m, const std::function<bool(const BurstLocation&)>& pred) {
  for (uint32_t b = 0; b < m.bursts(); ++b)
    if (pred(m.location(b))) return b;
  ADD_FAILURE() << "no burst found";
  return 0;
}

// ------------------------------------------------------------------ config

TEST(SdramConfig, DefaultsAreValidAndDerive) {
  SdramConfig c;
  EXPECT_NO_THROW(c.validate());
  EXPECT_EQ(c.beat_cycles(), 8u);   // SDR: 8 beats, 8 memory cycles
  EXPECT_EQ(c.burst_bytes(), 16u);  // 8 words x 16 bit
  EXPECT_EQ(c.bursts_per_row(), 64u);
  EXPECT_EQ(c.rows_per_bank(), 8192u);  // 32 MB / 4 banks / 1 KiB
  EXPECT_EQ(c.mem_ratio(), 133u);
  EXPECT_EQ(c.pipe_ratio(), 125u);
  EXPECT_DOUBLE_EQ(c.peak_bytes_per_mem_cycle(), 8.0);  // 4 modules x 2 bytes
  c.ddr = true;
  EXPECT_EQ(c.beat_cycles(), 4u);
}

TEST(SdramConfig, BadValuesNameTheKey) {
  struct Case {
    const char* key;
    std::function<void(SdramConfig&)> set;
  };
  const std::vector<Case> cases = {
      {"memory.modules", [](SdramConfig& c) { c.modules = 0; }},
      {"memory.banks", [](SdramConfig& c) { c.banks = 33; }},
      {"memory.word_bits", [](SdramConfig& c) { c.word_bits = 12; }},
      {"memory.bus_bits", [](SdramConfig& c) { c.bus_bits = 24; }},
      {"memory.burst_length", [](SdramConfig& c) { c.burst_length = 3; }},
      {"memory.burst_length", [](SdramConfig& c) { c.burst_length = 4; }},  // 4 x 16 bit != 8 words
      {"memory.burst_length", [](SdramConfig& c) { c.bus_bits = 128; c.burst_length = 1; c.ddr = true; }},
      {"memory.row_bytes", [](SdramConfig& c) { c.row_bytes = 8; }},
      {"memory.row_bytes", [](SdramConfig& c) { c.row_bytes = 1000; }},
      {"memory.module_mbytes", [](SdramConfig& c) { c.module_mbytes = 0; }},
      {"memory.t_rcd", [](SdramConfig& c) { c.t_rcd = 0; }},
      {"memory.t_cl", [](SdramConfig& c) { c.t_cl = 0; }},
      {"memory.t_rp", [](SdramConfig& c) { c.t_rp = 0; }},
      {"memory.t_ras", [](SdramConfig& c) { c.t_ras = 0; }},
      {"memory.t_rc", [](SdramConfig& c) { c.t_rc = 8; }},  // < t_ras + t_rp
      {"memory.t_rrd", [](SdramConfig& c) { c.t_rrd = 0; }},
      {"memory.t_ccd", [](SdramConfig& c) { c.t_ccd = 0; }},
      {"memory.t_rfc", [](SdramConfig& c) { c.t_rfc = 0; }},
      {"memory.t_refi", [](SdramConfig& c) { c.t_refi = 10; }},
      {"memory.mem_clock_mhz", [](SdramConfig& c) { c.mem_clock_mhz = 0.0; }},
      {"memory.mem_clock_mhz", [](SdramConfig& c) { c.mem_clock_mhz = std::nan(""); }},
      {"memory.pipeline_clock_mhz", [](SdramConfig& c) { c.pipeline_clock_mhz = -125.0; }},
      {"memory.mem_clock_mhz", [](SdramConfig& c) { c.mem_clock_mhz = 2000.5; }},  // over 16 x 125 MHz
      {"memory.mem_clock_mhz", [](SdramConfig& c) { c.pipeline_clock_mhz = 2200; }},  // under 1/16
      {"memory.request_fifo_depth", [](SdramConfig& c) { c.request_fifo_depth = 0; }},
      {"memory.queue_depth", [](SdramConfig& c) { c.queue_depth = 17; }},
      {"memory.return_depth", [](SdramConfig& c) { c.return_depth = 0; }},
      {"memory.response_fifo_depth", [](SdramConfig& c) { c.response_fifo_depth = 0; }},
  };
  for (const Case& k : cases) {
    SdramConfig c;
    k.set(c);
    try {
      c.validate();
      ADD_FAILURE() << k.key << ": no error";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), k.key) << e.what();
      EXPECT_NE(std::string(e.what()).find(k.key), std::string::npos) << e.what();
    }
  }
  try {
    parse_layout("diagonal");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "memory.layout");
  }
  EXPECT_EQ(parse_layout("skewed"), VoxelLayout::Skewed);
  EXPECT_EQ(parse_layout("linear"), VoxelLayout::Linear);
  EXPECT_EQ(parse_layout("blocked"), VoxelLayout::Blocked);
}

TEST(SdramConfig, VolumeMustFit) {
  sim::Clock clock;
  SdramConfig c;
  c.module_mbytes = 1;  // 4 MB in all; a 256x256x64 16-bit volume is 8 MB
  try {
    VoxelMemory mem(clock, c, make_volume({256, 256, 64}));
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "memory.module_mbytes") << e.what();
  }
  c = SdramConfig{};
  c.word_bits = 8;
  c.bus_bits = 8;
  try {
    VoxelMemory mem(clock, c, make_volume({4, 4, 4}, 12));
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "memory.word_bits") << e.what();
  }
}

// ------------------------------------------------------------------ mapping

TEST(FastDiv, MatchesDivision) {
  std::mt19937 rng(7);
  for (uint32_t d : {1u, 2u, 3u, 4u, 7u, 64u, 100u, 127u, 128u, 1000003u, 0x7fffffffu, 0xffffffffu}) {
    const FastDiv f(d);
    for (uint32_t n : {0u, 1u, d - 1, d, d + 1, 0xffffffffu, 0xfffffffeu}) {
      EXPECT_EQ(f.div(n), n / d) << n << " / " << d;
      EXPECT_EQ(f.mod(n), n % d) << n << " % " << d;
    }
    for (int i = 0; i < 10000; ++i) {
      const uint32_t n = uint32_t(rng());
      ASSERT_EQ(f.div(n), n / d) << n << " / " << d;
    }
  }
}

// Every voxel has one address, no two share one, and burst -> voxels inverts it.
void check_bijection(const SdramConfig& c, std::array<int, 3> dims) {
  c.validate();
  const VoxelMapper m(c, dims);
  std::set<std::tuple<uint32_t, uint32_t, uint32_t, uint32_t, uint32_t>> seen;
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x) {
        const VoxelAddress a = m.address_of(x, y, z);
        const BurstLocation& l = a.location;
        ASSERT_LT(l.module, c.modules);
        ASSERT_LT(l.bank, c.banks);
        ASSERT_LT(l.row, m.rows_used());
        ASSERT_EQ(l.column % c.burst_length, 0u);
        ASSERT_LT(l.column, c.row_bytes * 8 / c.bus_bits);
        ASSERT_LT(a.word, kBurstWords);
        ASSERT_TRUE(seen.emplace(l.module, l.bank, l.row, l.column, a.word).second)
            << layout_name(c.layout) << ": two voxels at one address, second (" << x << "," << y << "," << z << ")";
        const uint32_t b = m.burst_of(x, y, z);
        ASSERT_LT(b, m.bursts());
        const BurstVoxels v = m.voxels_of(b);
        ASSERT_TRUE(v.valid >> a.word & 1);
        ASSERT_EQ(v.at[a.word], (VoxelCoord{x, y, z}));
      }
  // Padding words lie outside the volume; real ones cover it exactly once.
  size_t real = 0;
  std::set<std::pair<uint32_t, uint32_t>> slots;  // (module, slot): bursts never share storage
  for (uint32_t b = 0; b < m.bursts(); ++b) {
    const BurstVoxels v = m.voxels_of(b);
    ASSERT_NE(v.valid, 0) << "burst " << b << " holds no voxel";
    for (unsigned w = 0; w < kBurstWords; ++w) {
      const VoxelCoord& p = v.at[w];
      const bool inside = p.x < dims[0] && p.y < dims[1] && p.z < dims[2];
      ASSERT_EQ(inside, bool(v.valid >> w & 1));
      real += inside;
    }
    const BurstLocation l = m.location(b);
    ASSERT_LT(m.slot(l), m.slots_per_module());
    ASSERT_TRUE(slots.emplace(l.module, m.slot(l)).second);
  }
  EXPECT_EQ(real, size_t(dims[0]) * dims[1] * dims[2]);
}

TEST(VoxelMapper, BijectionOverOddDims) {
  for (VoxelLayout layout : kLayouts) {
    SCOPED_TRACE(layout_name(layout));
    SdramConfig c;
    c.layout = layout;
    check_bijection(c, {13, 7, 5});
    check_bijection(c, {37, 53, 29});
    check_bijection(c, {1, 1, 1});
    c.modules = 3;  // not a power of two
    c.banks = 2;
    c.row_bytes = 48;
    check_bijection(c, {37, 53, 29});
  }
}

// The point of the skew: any 4 consecutive blocks along x, y or z are in 4 different
// modules, and a module's consecutive blocks along an axis are in different banks.
TEST(VoxelMapper, SkewKeepsEveryModuleAndBankBusyOnEveryAxis) {
  SdramConfig c;  // 4 modules, 4 banks
  const std::array<int, 3> dims{75, 66, 41};
  const VoxelMapper m(c, dims);
  const auto& g = m.grid();
  auto id = [&](uint32_t x, uint32_t y, uint32_t z) { return x + g[0] * (y + g[1] * z); };
  for (int axis = 0; axis < 3; ++axis)
    for (uint32_t z = 0; z < g[2]; ++z)
      for (uint32_t y = 0; y < g[1]; ++y)
        for (uint32_t x = 0; x < g[0]; ++x) {
          std::array<uint32_t, 3> p{x, y, z};
          if (p[axis] + 3 >= g[axis]) continue;
          std::set<uint32_t> modules;
          for (uint32_t k = 0; k < 4; ++k) {
            std::array<uint32_t, 3> q = p;
            q[axis] += k;
            modules.insert(m.location(id(q[0], q[1], q[2])).module);
          }
          ASSERT_EQ(modules.size(), 4u) << "axis " << axis << " at block " << x << "," << y << "," << z;
          if (p[axis] + 4 * 3 >= g[axis]) continue;
          std::set<uint32_t> banks;  // the same module every 4 blocks
          for (uint32_t k = 0; k < 4; ++k) {
            std::array<uint32_t, 3> q = p;
            q[axis] += 4 * k;
            const BurstLocation l = m.location(id(q[0], q[1], q[2]));
            ASSERT_EQ(l.module, m.location(id(x, y, z)).module);
            banks.insert(l.bank);
          }
          ASSERT_EQ(banks.size(), 4u) << "axis " << axis << " at block " << x << "," << y << "," << z;
        }
  // Without the skew, a grid 4k blocks wide puts a whole column along y in one module.
  c.layout = VoxelLayout::Blocked;
  const VoxelMapper b(c, {64, 64, 64});
  std::set<uint32_t> modules;
  for (uint32_t y = 0; y < 32; ++y) modules.insert(b.location(b.burst_of(6, 2 * int(y), 10)).module);
  EXPECT_EQ(modules.size(), 1u);
}

// ------------------------------------------------------------------ timing

// Unloaded read: ACTIVATE in the first memory cycle after the request is accepted,
// READ tRCD later, the first beat tCL after that, the last beat (beats - 1) later; the
// response is visible the pipeline cycle after the one in which the last beat arrives.
TEST(VoxelMemoryTiming, UnloadedLatencyIsTrcdPlusClPlusBurst) {
  const SdramConfig c = analytic_config();
  Rig rig(c, make_volume({64, 8, 8}));
  const uint64_t pushed = rig.clock.now;
  rig.request(5);
  const uint64_t visible = rig.wait_response();
  const uint64_t expect = c.t_rcd + c.t_cl + c.burst_length;  // 3 + 3 + 8 = 14
  EXPECT_EQ(visible - (pushed + 1), expect);  // accepted in the cycle after the push
  EXPECT_EQ(rig.mem.latency_max(), expect);
  EXPECT_EQ(rig.mem.totals().row_misses, 1u);
  EXPECT_EQ(rig.mem.totals().activates, 1u);
}

// Pipeline cycles of the same unloaded read for other clock ratios, from first
// principles: after t pipeline cycles the memory has run floor(t * fm / fp) cycles.
TEST(VoxelMemoryTiming, UnloadedLatencyThroughTheClockRatio) {
  for (auto [fm, fp] : {std::pair{133.0, 125.0}, std::pair{100.0, 125.0}, std::pair{250.0, 125.0},
                        std::pair{133.333, 100.0}}) {
    SdramConfig c = analytic_config();
    c.mem_clock_mhz = fm;
    c.pipeline_clock_mhz = fp;
    const uint64_t km = uint64_t(std::llround(fm * 1000)), kp = uint64_t(std::llround(fp * 1000));
    auto mem_cycles_before = [&](uint64_t t) { return t * km / kp; };  // run in pipeline cycles 0..t-1
    for (uint64_t start = 0; start < 12; ++start) {
      Rig rig(c, make_volume({64, 8, 8}));
      for (uint64_t i = 0; i < start; ++i) rig.step();
      rig.request(3);
      const uint64_t accepted = rig.clock.now + 1;
      const uint64_t visible = rig.wait_response();
      const uint64_t last_beat = mem_cycles_before(accepted) + c.t_rcd + c.t_cl + c.burst_length - 1;
      uint64_t t = 0;  // the pipeline cycle in which memory cycle last_beat runs
      while (mem_cycles_before(t + 1) <= last_beat) ++t;
      EXPECT_EQ(visible, t + 1) << fm << "/" << fp << " MHz, accepted in cycle " << accepted;
      EXPECT_EQ(rig.mem.latency_max(), t + 1 - accepted);
    }
  }
}

TEST(VoxelMemoryTiming, RowHitCostsClPlusBurst) {
  const SdramConfig c = analytic_config();
  Rig rig(c, make_volume({64, 32, 16}));
  const VoxelMapper& m = rig.mem.mapper();
  const uint32_t a = find_burst(m, [](const BurstLocation& l) { return l.module == 0 && l.bank == 0 && l.row == 0; });
  const uint32_t b = find_burst(m, [&](const BurstLocation& l) {
    return l.module == 0 && l.bank == 0 && l.row == 0 && l.column != m.location(a).column;
  });
  rig.request(a);
  rig.wait_response();
  for (int i = 0; i < 20; ++i) rig.step();
  const uint64_t pushed = rig.clock.now;
  rig.request(b);
  EXPECT_EQ(rig.wait_response() - (pushed + 1), c.t_cl + c.burst_length);  // 11
  EXPECT_EQ(rig.mem.totals().row_hits, 1u);
  EXPECT_EQ(rig.mem.totals().row_misses, 1u);

  // Back to back to one open row: the second burst follows the first on the data bus.
  rig.request(a);
  rig.step();
  rig.request(b);
  const uint64_t first = rig.wait_response();
  EXPECT_EQ(rig.wait_response() - first, c.burst_length);
}

// Another row of the same bank: PRECHARGE (not before tRAS after the ACTIVATE, nor
// before the previous burst has left the row), tRP, ACTIVATE (not before tRC after
// the previous one), tRCD, READ.
TEST(VoxelMemoryTiming, RowMissPaysPrechargeRasAndRc) {
  for (auto [ras, rc] : {std::pair{6u, 9u}, std::pair{20u, 23u}, std::pair{6u, 30u}}) {
    SdramConfig c = analytic_config();
    c.t_ras = ras;
    c.t_rc = rc;
    Rig rig(c, make_volume({64, 32, 16}));
    const VoxelMapper& m = rig.mem.mapper();
    const uint32_t a = find_burst(m, [](const BurstLocation& l) { return l.module == 0 && l.bank == 0 && l.row == 0; });
    const uint32_t b = find_burst(m, [](const BurstLocation& l) { return l.module == 0 && l.bank == 0 && l.row == 1; });
    // Idle bank with row 0 open, long after its last command: only tRP shows.
    rig.request(a);
    rig.wait_response();
    for (int i = 0; i < 50; ++i) rig.step();
    const uint64_t pushed = rig.clock.now;
    rig.request(b);
    EXPECT_EQ(rig.wait_response() - (pushed + 1), c.t_rp + c.t_rcd + c.t_cl + c.burst_length);

    // Back to back on a fresh memory: a (row 0) accepted in cycle t, b (row 1) in t + 1.
    Rig fresh(c, make_volume({64, 32, 16}));
    const uint64_t t = fresh.clock.now + 1;
    fresh.request(a);
    fresh.step();
    fresh.request(b);
    const uint64_t act_a = t, read_a = act_a + c.t_rcd;
    const uint64_t pre = std::max<uint64_t>(act_a + c.t_ras, read_a + c.burst_length);
    const uint64_t act_b = std::max<uint64_t>(pre + c.t_rp, act_a + c.t_rc);
    const uint64_t last_beat_b = act_b + c.t_rcd + c.t_cl + c.burst_length - 1;
    EXPECT_EQ(fresh.wait_response(), read_a + c.t_cl + c.burst_length) << "tRAS " << ras << " tRC " << rc;
    EXPECT_EQ(fresh.wait_response(), last_beat_b + 1) << "tRAS " << ras << " tRC " << rc;
  }
}

// Two banks of one module in parallel: the second ACTIVATE waits only tRRD, and its
// burst follows the first on the data bus.
TEST(VoxelMemoryTiming, BanksWorkInParallel) {
  const SdramConfig c = analytic_config();
  Rig rig(c, make_volume({64, 32, 16}));
  const VoxelMapper& m = rig.mem.mapper();
  const uint32_t a = find_burst(m, [](const BurstLocation& l) { return l.module == 0 && l.bank == 0; });
  const uint32_t b = find_burst(m, [](const BurstLocation& l) { return l.module == 0 && l.bank == 1; });
  const uint64_t t = rig.clock.now + 1;  // a accepted in t, b in t + 1
  rig.request(a);
  rig.step();
  rig.request(b);
  const uint64_t read_a = t + c.t_rcd;
  const uint64_t act_b = std::max<uint64_t>(t + 1, t + c.t_rrd);
  const uint64_t read_b = std::max<uint64_t>(act_b + c.t_rcd, read_a + std::max(c.t_ccd, c.burst_length));
  EXPECT_EQ(rig.wait_response(), read_a + c.t_cl + c.burst_length);
  EXPECT_EQ(rig.wait_response(), read_b + c.t_cl + c.burst_length);
  EXPECT_EQ(rig.mem.totals().activates, 2u);
  EXPECT_EQ(rig.mem.totals().precharges, 0u);
}

TEST(VoxelMemoryTiming, RefreshEveryTrefiCostsTrfc) {
  SdramConfig c = analytic_config();
  c.t_refi = 200;
  {  // Idle: one REFRESH per module at every multiple of tREFI.
    Rig rig(c, make_volume({16, 8, 8}));
    const uint64_t n = 1000;
    for (uint64_t i = 0; i < n; ++i) rig.step();
    for (unsigned m = 0; m < c.modules; ++m) EXPECT_EQ(rig.mem.counters(m).refreshes, (n - 1) / c.t_refi);
  }
  {  // A request accepted in the cycle of the refresh waits the whole tRFC.
    Rig rig(c, make_volume({16, 8, 8}));
    while (rig.clock.now + 1 < c.t_refi) rig.step();
    rig.request(0);
    const uint64_t visible = rig.wait_response();
    EXPECT_EQ(visible - c.t_refi, c.t_rfc + c.t_rcd + c.t_cl + c.burst_length);
  }
  {  // An open row is closed for the refresh: the next read to it is a miss again.
    Rig rig(c, make_volume({16, 8, 8}));
    rig.request(0);
    rig.wait_response();
    while (rig.clock.now < c.t_refi + 50) rig.step();  // after the first refresh
    rig.request(0);
    const uint64_t pushed = rig.clock.now;
    EXPECT_EQ(rig.wait_response() - (pushed + 1), c.t_rcd + c.t_cl + c.burst_length);
    EXPECT_EQ(rig.mem.totals().row_misses, 2u);
    EXPECT_EQ(rig.mem.counters(0).precharges, 1u);
  }
}

// ------------------------------------------------------------------ streams

struct Stream {
  uint64_t cycles = 0;
  std::vector<std::vector<BurstResponse>> per_module;  // in arrival order
};

// How the requests of a stream enter the memory.
enum class Issue {
  PerModule,  // each module gets its share of the order as fast as it takes it: the memory alone
  InOrder,    // one address generator: up to `modules` requests per cycle in stream order,
              // stopping at the first whose module FIFO is full (head-of-line blocking)
};

// Issues `order` and pops responses: every visible one each cycle, or with pop_every
// > 1 one every pop_every cycles. Tags are positions in `order`.
Stream run_stream(Rig& rig, const std::vector<uint32_t>& order, unsigned pop_every = 1,
                  Issue issue = Issue::PerModule) {
  VoxelMemory& mem = rig.mem;
  const unsigned modules = mem.config().modules;
  std::vector<std::vector<std::pair<uint32_t, uint64_t>>> queue(modules);  // (burst, tag)
  for (uint64_t i = 0; i < order.size(); ++i) queue[mem.mapper().location(order[i]).module].push_back({order[i], i});
  std::vector<size_t> next(modules, 0);
  size_t issued = 0;  // InOrder: next position in `order`
  Stream s;
  s.per_module.resize(modules);
  const uint64_t start = rig.clock.now;
  size_t received = 0;
  for (;;) {
    if ((rig.clock.now - start) % pop_every == 0) {
      while (mem.response_fifo().can_pop()) {
        const BurstResponse r = mem.response_fifo().pop();
        s.per_module[mem.mapper().location(r.burst).module].push_back(r);
        ++received;
        if (pop_every > 1) break;
      }
    }
    if (received == order.size()) break;  // cycles = the cycle of the last pop
    rig.step();
    if (issue == Issue::PerModule) {
      for (unsigned m = 0; m < modules; ++m)
        if (next[m] < queue[m].size() && mem.request_fifo(m).can_push()) {
          mem.request_fifo(m).push({queue[m][next[m]].second, queue[m][next[m]].first});
          ++next[m];
        }
    } else {
      for (unsigned k = 0; k < modules && issued < order.size(); ++k, ++issued) {
        auto& fifo = mem.request_fifo(mem.mapper().location(order[issued]).module);
        if (!fifo.can_push()) break;
        fifo.push({issued, order[issued]});
      }
    }
    if (rig.clock.now - start > 100 * order.size() + 100000) {
      ADD_FAILURE() << "stream did not finish";
      break;
    }
  }
  s.cycles = rig.clock.now - start;
  return s;
}

// Blocks in traversal order with `fast` the fastest-varying block axis.
std::vector<uint32_t> block_order(const VoxelMapper& m, int fast) {
  const auto& g = m.grid();
  const int a = fast, b = (fast + 1) % 3, c = (fast + 2) % 3;
  std::vector<uint32_t> order;
  std::array<uint32_t, 3> p{};
  for (p[c] = 0; p[c] < g[c]; ++p[c])
    for (p[b] = 0; p[b] < g[b]; ++p[b])
      for (p[a] = 0; p[a] < g[a]; ++p[a]) order.push_back(p[0] + g[0] * (p[1] + g[1] * p[2]));
  return order;
}

std::vector<uint32_t> all_bursts(const VoxelMapper& m) {
  std::vector<uint32_t> order(m.bursts());
  for (uint32_t b = 0; b < m.bursts(); ++b) order[b] = b;
  return order;
}

// Every response holds exactly the volume's voxels (padding 0); tags within a module
// ascend (request order kept); every request answered once.
void check_data(const VoxelMemory& mem, const Volume& v, const Stream& s, size_t requests) {
  size_t n = 0;
  for (const auto& responses : s.per_module) {
    for (size_t i = 0; i < responses.size(); ++i) {
      const BurstResponse& r = responses[i];
      if (i) {
        ASSERT_LT(responses[i - 1].tag, r.tag) << "reordered within a module";
      }
      const BurstVoxels bv = mem.mapper().voxels_of(r.burst);
      for (unsigned w = 0; w < kBurstWords; ++w) {
        const uint16_t want = bv.valid >> w & 1 ? v.at(bv.at[w].x, bv.at[w].y, bv.at[w].z) : 0;
        ASSERT_EQ(r.words[w], want) << "burst " << r.burst << " word " << w;
      }
    }
    n += responses.size();
  }
  EXPECT_EQ(n, requests);
}

TEST(VoxelMemoryData, EveryBurstBitExactInEveryLayout) {
  for (VoxelLayout layout : kLayouts)
    for (auto dims : {std::array<int, 3>{37, 53, 29}, std::array<int, 3>{13, 7, 5}, std::array<int, 3>{64, 48, 80}}) {
      for (int bits : {8, 12, 16}) {
        SCOPED_TRACE(std::string(layout_name(layout)) + " " + std::to_string(bits) + " bit " +
                     std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]));
        SdramConfig c;
        c.layout = layout;
        if (bits == 8) {  // 8-bit words on an 8-bit bus
          c.word_bits = 8;
          c.bus_bits = 8;
        }
        const Volume v = make_volume(dims, bits);
        Rig rig(c, v);
        const std::vector<uint32_t> order = all_bursts(rig.mem.mapper());
        const Stream s = run_stream(rig, order);
        check_data(rig.mem, v, s, order.size());
        EXPECT_TRUE(rig.mem.idle());
      }
    }
}

// The host's copy of the SDRAM is kept by burst, not by address: the widest
// organisation (64 modules x 32 banks x 64 KiB rows) took 256 MiB of host
// memory for a tiny volume; it still delivers every voxel.
TEST(VoxelMemoryData, WidestOrganisationStoresATinyVolume) {
  SdramConfig c;
  c.modules = 64;
  c.banks = 32;
  c.row_bytes = 65536;
  c.word_bits = 8;
  c.bus_bits = 8;
  c.module_mbytes = 65536;
  for (VoxelLayout layout : kLayouts) {
    SCOPED_TRACE(layout_name(layout));
    c.layout = layout;
    const Volume v = make_volume({9, 5, 3}, 8);
    Rig rig(c, v);
    const std::vector<uint32_t> order = all_bursts(rig.mem.mapper());
    const Stream s = run_stream(rig, order);
    check_data(rig.mem, v, s, order.size());
  }
}

// Bytes per memory cycle of a long stream of row hits over every bank and module:
// modules x bus width, the peak.
TEST(VoxelMemoryBandwidth, PeakIsModulesTimesBusTimesClock) {
  for (bool ddr : {false, true}) {
    SdramConfig c;
    c.layout = VoxelLayout::Linear;
    c.t_refi = 0;
    c.ddr = ddr;
    const Volume v = make_volume({256, 64, 32});
    Rig rig(c, v);
    const std::vector<uint32_t> order = all_bursts(rig.mem.mapper());
    const Stream s = run_stream(rig, order);
    const double bytes = double(order.size()) * c.burst_bytes();
    const double peak_mem = c.modules * c.bus_bits / 8.0 * (ddr ? 2 : 1);  // bytes per memory cycle
    const double per_mem_cycle = bytes / double(rig.mem.mem_cycles());
    const double per_cycle = bytes / double(s.cycles);
    std::printf("  peak %s: %.3f bytes/memory cycle (peak %.1f), %.3f bytes/pipeline cycle (peak %.3f), "
                "row hit rate %.4f\n",
                ddr ? "DDR" : "SDR", per_mem_cycle, peak_mem, per_cycle, peak_mem * 133.0 / 125.0,
                double(rig.mem.totals().row_hits) / double(order.size()));
    EXPECT_GT(per_mem_cycle, 0.999 * peak_mem);
    EXPECT_LE(per_mem_cycle, peak_mem);
    EXPECT_NEAR(per_cycle, peak_mem * 133.0 / 125.0, 0.001 * peak_mem);
    EXPECT_NEAR(rig.mem.bytes_per_cycle(), per_cycle, 1e-9);
    check_data(rig.mem, v, s, order.size());
  }
}

// The skewed layout sustains nearly the peak streaming along x, y or z (refresh on,
// one address generator issuing in stream order); plain mini-blocks collapse to about
// one module along y and z when the grid is 4k blocks wide.
TEST(VoxelMemoryBandwidth, SkewedSustainsEveryAxis) {
  const Volume v = make_volume({256, 64, 32});  // 128 x 32 x 16 blocks: rows change often along y, z
  for (VoxelLayout layout : {VoxelLayout::Skewed, VoxelLayout::Blocked})
    for (int axis = 0; axis < 3; ++axis) {
      SdramConfig c;
      c.layout = layout;
      Rig rig(c, v);
      const std::vector<uint32_t> order = block_order(rig.mem.mapper(), axis);
      const Stream s = run_stream(rig, order, 1, Issue::InOrder);
      const double rate = double(order.size()) * c.burst_bytes() / double(s.cycles);
      const double peak = c.peak_bytes_per_pipeline_cycle();
      const auto t = rig.mem.totals();
      std::printf("  %s along %c: %.3f bytes/cycle = %.1f %% of peak, row hits %.3f, %llu refreshes\n",
                  layout_name(layout), "xyz"[axis], rate, 100 * rate / peak,
                  double(t.row_hits) / double(t.row_hits + t.row_misses), (unsigned long long)t.refreshes);
      if (layout == VoxelLayout::Skewed) {
        EXPECT_GT(rate, 0.97 * peak) << "axis " << axis;
      } else if (axis > 0) {
        EXPECT_LT(rate, 0.4 * peak) << "axis " << axis;
      }
      check_data(rig.mem, v, s, order.size());
    }
}

// A consumer slower than the memory: the response FIFO fills, modules stop issuing,
// and every burst still arrives, in order per module, with its data.
TEST(VoxelMemoryBackPressure, SlowConsumerDelaysButLosesNothing) {
  const Volume v = make_volume({37, 21, 19});
  for (VoxelLayout layout : kLayouts) {
    SdramConfig c;
    c.layout = layout;
    c.response_fifo_depth = 2;
    c.return_depth = 2;
    Rig rig(c, v);
    const std::vector<uint32_t> order = all_bursts(rig.mem.mapper());
    const unsigned every = 7;
    const Stream s = run_stream(rig, order, every);
    check_data(rig.mem, v, s, order.size());
    EXPECT_GE(s.cycles, order.size() * every - every);
    EXPECT_LE(s.cycles, order.size() * every + 100);
    EXPECT_EQ(rig.mem.response_fifo().peak_occupancy(), 2u);
  }
}

// Random response stalls change the cycle count and nothing else.
TEST(VoxelMemoryStalls, ChangeTimingNeverData) {
  const Volume v = make_volume({45, 30, 17});
  for (VoxelLayout layout : kLayouts) {
    SdramConfig c;
    c.layout = layout;
    Rig plain(c, v);
    const std::vector<uint32_t> order = block_order(plain.mem.mapper(), 1);
    const Stream a = run_stream(plain, order);
    for (uint64_t seed : {1u, 2u, 3u}) {
      Rig stalled(c, v);
      stalled.mem.inject_stalls(seed, 0.3);
      const Stream b = run_stream(stalled, order);
      check_data(stalled.mem, v, b, order.size());
      EXPECT_GE(b.cycles, a.cycles);
      EXPECT_GT(stalled.mem.latency_avg(), plain.mem.latency_avg());
      for (size_t m = 0; m < a.per_module.size(); ++m) {
        ASSERT_EQ(a.per_module[m].size(), b.per_module[m].size());
        for (size_t i = 0; i < a.per_module[m].size(); ++i) {
          ASSERT_EQ(a.per_module[m][i].tag, b.per_module[m][i].tag);
          ASSERT_EQ(a.per_module[m][i].words, b.per_module[m][i].words);
        }
      }
      Rig again(c, v);  // the same seed gives the same timing
      again.mem.inject_stalls(seed, 0.3);
      EXPECT_EQ(run_stream(again, order).cycles, b.cycles);
    }
  }
}

// Ideal memory: one burst per module per cycle, each visible the cycle after it was accepted.
TEST(VoxelMemoryIdeal, OneBurstPerModulePerCycleLatencyOne) {
  SdramConfig c;
  c.ideal = true;
  const Volume v = make_volume({64, 64, 16});
  Rig rig(c, v);
  const std::vector<uint32_t> order = block_order(rig.mem.mapper(), 0);
  const Stream s = run_stream(rig, order);
  check_data(rig.mem, v, s, order.size());
  // Each module's share enters one per cycle from cycle 1 (the driver pushes after the
  // first tick) and leaves one cycle after: share + 2 cycles.
  size_t share = 0;
  for (const auto& r : s.per_module) share = std::max(share, r.size());
  EXPECT_EQ(s.cycles, share + 2);
  EXPECT_EQ(rig.mem.latency_max(), 1u);
  EXPECT_DOUBLE_EQ(rig.mem.latency_avg(), 1.0);
  EXPECT_EQ(rig.mem.totals().activates, 0u);
}

TEST(VoxelMemoryErrors, WrongModuleOrBadBurstIsASimError) {
  SdramConfig c;
  Rig rig(c, make_volume({16, 16, 16}));
  const uint32_t b = find_burst(rig.mem.mapper(), [](const BurstLocation& l) { return l.module == 1; });
  rig.mem.request_fifo(0).push({0, b});
  rig.step();
  try {
    rig.step();
    ADD_FAILURE() << "no error";
  } catch (const sim::SimError& e) {
    EXPECT_NE(std::string(e.what()).find("lives in module 1 but was requested from module 0"), std::string::npos)
        << e.what();
  }
  Rig rig2(c, make_volume({16, 16, 16}));
  rig2.mem.request_fifo(2).push({0, 1u << 30});
  rig2.step();
  EXPECT_THROW(rig2.step(), sim::SimError);
}

TEST(VoxelMemoryStats, RegisteredWithUnitsAndConsistent) {
  SdramConfig c;
  const Volume v = make_volume({40, 40, 40});
  Rig rig(c, v);
  sim::Stats stats;
  sim::Registry registry(stats);
  rig.mem.register_stats(registry);
  const std::vector<uint32_t> order = block_order(rig.mem.mapper(), 2);
  const Stream s = run_stream(rig, order);
  const double n = double(order.size());
  EXPECT_EQ(stats.value("voxmem.bursts"), n);
  EXPECT_EQ(stats.value("voxmem.bytes"), n * 16);
  EXPECT_EQ(stats.value("voxmem.row_hits") + stats.value("voxmem.row_misses"), n);
  // Every ACTIVATE serves a READ, except when a refresh closes a row opened for a
  // request that had not read yet: it is opened again (one miss, two activates).
  EXPECT_LE(stats.value("voxmem.row_misses"), stats.value("voxmem.activates"));
  EXPECT_GE(stats.value("voxmem.row_misses") + stats.value("voxmem.refreshes") * c.banks, stats.value("voxmem.activates"));
  EXPECT_NEAR(stats.value("voxmem.bandwidth"), n * 16 / double(rig.clock.now), 1e-9);
  EXPECT_NEAR(stats.value("voxmem.bandwidth_gbs"), stats.value("voxmem.bandwidth") * 0.125, 1e-9);
  EXPECT_NEAR(stats.value("voxmem.peak_bandwidth"), 8.0 * 133 / 125, 1e-9);
  EXPECT_GE(stats.value("voxmem.latency_max"), stats.value("voxmem.latency_avg"));
  EXPECT_GE(stats.value("voxmem.latency_avg"), 10.0);
  EXPECT_GT(stats.value("voxmem.mem_cycles"), double(rig.clock.now));
  double busy = 0;
  for (int m = 0; m < 4; ++m) busy += stats.value("voxmem.m" + std::to_string(m) + ".busy");
  EXPECT_GT(busy, 0.0);
  EXPECT_TRUE(stats.contains("voxmem.m3.requests.peak_occupancy"));
  EXPECT_TRUE(stats.contains("voxmem.responses.storage_bits"));
  EXPECT_NE(registry.dump().find("voxmem"), std::string::npos);
  for (const auto& e : stats.snapshot()) EXPECT_FALSE(e.unit.empty()) << e.name;
  (void)s;
}

// Not a pass/fail test: the host CPU time of one tick with 4 modules (thread CPU
// time, so other processes on the machine matter less), with a minimal driver: each
// module fed from a prepared list, responses popped and dropped. Skewed layout, the
// default (133/125 MHz) config, streaming along x and along y (a row miss per burst,
// every bank busy), ideal memory along y, and idle.
double cpu_ns() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e9 + double(t.tv_nsec);
}

double ns_per_tick(const SdramConfig& c, const Volume& v, int axis, uint64_t* ticks) {
  sim::Clock clock;
  VoxelMemory mem(clock, c, v);
  std::vector<std::vector<uint32_t>> share(c.modules);
  for (uint32_t b : block_order(mem.mapper(), axis)) share[mem.mapper().location(b).module].push_back(b);
  std::vector<size_t> next(c.modules, 0);
  size_t left = mem.mapper().bursts();
  uint64_t sum = 0;
  const double t0 = cpu_ns();
  while (left) {
    while (mem.response_fifo().can_pop()) sum += mem.response_fifo().pop().words[0], --left;
    mem.tick();
    ++clock.now;
    for (unsigned m = 0; m < c.modules; ++m)
      if (next[m] < share[m].size() && mem.request_fifo(m).can_push()) mem.request_fifo(m).push({0, share[m][next[m]++]});
  }
  const double t1 = cpu_ns();
  EXPECT_GT(sum, 0u);
  *ticks = clock.now;
  return (t1 - t0) / double(clock.now);
}

TEST(VoxelMemorySpeed, NanosecondsPerTick) {
  const Volume v = make_volume({256, 256, 64});
  SdramConfig c;
  uint64_t ticks;
  for (int axis : {0, 1}) {
    const double ns = ns_per_tick(c, v, axis, &ticks);
    std::printf("  tick, streaming along %c: %.1f ns (%llu ticks)\n", "xyz"[axis], ns, (unsigned long long)ticks);
    RecordProperty(std::string("ns_per_tick_") + "xyz"[axis], std::to_string(ns));
  }
  c.ideal = true;
  const double ideal = ns_per_tick(c, v, 1, &ticks);
  std::printf("  tick, ideal memory along y (4 bursts per tick): %.1f ns (%llu ticks)\n", ideal,
              (unsigned long long)ticks);
  c.ideal = false;
  Rig rig(c, v);
  const uint64_t n = 2000000;
  const double t0 = cpu_ns();
  for (uint64_t i = 0; i < n; ++i) rig.step();
  const double idle = (cpu_ns() - t0) / double(n);
  std::printf("  tick, idle: %.1f ns\n", idle);
  RecordProperty("ns_per_tick_idle", std::to_string(idle));
}

}  // namespace
}  // namespace vpsim::hw
