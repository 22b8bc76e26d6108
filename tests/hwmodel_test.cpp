// The hardware model's base plane equals the golden's in every bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>
#include <typeinfo>

#include "golden/volumes/builtin.h"
#include "golden/frame/frame.h"
#include "golden/input/quote.h"
#include "golden/raycaster.h"
#include "golden/scene/scene.h"
#include "hwmodel/chip.h"
#include "hwmodel/config_error.h"
#include "hwmodel/object_order/cycle_bound.h"
#include "hwmodel/hw_config.h"
#include "hwmodel/voxel_memory/voxel_mapper.h"
#include "tests/hw_check.h"

namespace vpsim {
namespace {

TEST(HwModel, AxisViewIdealMemory) {
  check({"builtin:noise?dims=12x10x9&bits=12", {"view.direction=[0.0,0.0,-1.0]", "view.width=64", "view.height=64"},
         ideal()});
}

TEST(HwModel, ObliqueViewsAllPipelineCounts) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (int P : {1, 2, 4, 8}) {
    for (int n = 0; n < 4; ++n) {
      std::ostringstream d;
      d << "view.direction=[" << uni(rng) << "," << uni(rng) << "," << uni(rng) << "]";
      check({"builtin:marschner-lobb?dims=17x13x11&bits=12", {d.str(), "view.width=48", "view.height=48"},
             ideal(P)});
    }
  }
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {


TEST(HwModel, SixPrincipalDirectionsWithSdram) {
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {1, -1}) {
      std::array<double, 3> d{0.3, -0.2, 0.25};
      d[size_t(axis)] = sign;
      std::ostringstream s;
      s << "view.direction=[" << d[0] << "," << d[1] << "," << d[2] << "]";
      hw::HwConfig h;  // the default: 4 pipelines, skewed SDRAM
      check({"builtin:marschner-lobb?dims=37x23x19&bits=12", {s.str(), "view.width=64", "view.height=64"}, h});
    }
}

TEST(HwModel, ThirtyRandomViewsOddVolumes) {
  std::mt19937 rng(5);
  const char* volumes[] = {"builtin:marschner-lobb?dims=37x53x29&bits=12", "builtin:shepp-logan?dims=24x18x30&bits=12",
                           "builtin:noise?dims=13x7x11&bits=8&spacing=1,1.5,0.75"};
  for (int n = 0; n < 30; ++n) {
    hw::HwConfig h;
    h.pipelines = 1 << (n % 4);
    h.memory.layout = n % 3 == 0 ? hw::VoxelLayout::Linear : (n % 3 == 1 ? hw::VoxelLayout::Blocked : hw::VoxelLayout::Skewed);
    const std::string vol = volumes[n % 3];
    check({vol, {random_direction(rng), "view.width=48", "view.height=48"}, h});
  }
}

TEST(HwModel, SupersamplingModesAndClassification) {
  std::mt19937 rng(9);
  for (const auto& o : kModeOptions) {
    std::vector<std::string> scene = o;
    scene.push_back(random_direction(rng));
    scene.push_back("view.width=48");
    scene.push_back("view.height=48");
    check({"builtin:marschner-lobb?dims=21x19x17&bits=12", scene, hw::HwConfig{}});
  }
}

TEST(HwModel, CropPresetsAndCutPlanes) {
  std::mt19937 rng(3);
  for (const char* preset : {"subvolume", "cross", "inverted-cross", "fence", "inverted-fence"}) {
    check({"builtin:shepp-logan?dims=25x21x23&bits=12",
           {random_direction(rng), "view.width=48", "view.height=48", "crop.enabled=true",
            std::string("crop.preset=\"") + preset + "\"", "crop.x=[5,18]", "crop.y=[4,15]", "crop.z=[6,16]"},
           hw::HwConfig{}});
  }
  check({"builtin:shepp-logan?dims=25x21x23&bits=12",
         {random_direction(rng), "view.width=48", "view.height=48",
          "clip=[{normal=[1.0,0.5,0.2],distance=-2.0,thickness=6.0,falloff=2.0},"
          "{normal=[0.0,0.0,1.0],distance=3.0,keep=\"outside\"}]"},
         hw::HwConfig{}});
}

TEST(HwModel, TimingNeverChangesThePicture) {
  std::mt19937 rng(21);
  const std::string view = random_direction(rng);
  hw::HwConfig base;
  const hw::ChipResult r0 = check({"builtin:marschner-lobb?dims=19x17x15&bits=12", {view}, base});
  hw::HwConfig stalls = base;
  stalls.stall_rate = 0.2;
  stalls.seed = 7;
  const hw::ChipResult r1 = check({"builtin:marschner-lobb?dims=19x17x15&bits=12", {view}, stalls});
  EXPECT_GT(r1.cycles, r0.cycles);
  hw::HwConfig slow = base;
  slow.memory.t_cl = 6;
  slow.memory.t_rcd = 8;
  slow.link_fifo_depth = 2;
  const hw::ChipResult r2 = check({"builtin:marschner-lobb?dims=19x17x15&bits=12", {view}, slow});
  EXPECT_GE(r2.cycles, r0.cycles);
  // Same seed, same cycles: the run is deterministic.
  EXPECT_EQ(check({"builtin:marschner-lobb?dims=19x17x15&bits=12", {view}, stalls}).cycles, r1.cycles);
}

TEST(HwModel, BadConfigurationsAreErrors) {
  hw::HwConfig h;
  h.pipelines = 3;
  EXPECT_THROW(check({"builtin:sphere?n=8", {}, h}), hw::ConfigError);
  h = hw::HwConfig{};
  h.slice_slots = 3;
  EXPECT_THROW(check({"builtin:sphere?n=8", {}, h}), hw::ConfigError);
  EXPECT_THROW(check({"builtin:sphere?n=8", {"sampling.gradient=\"voxel-interpolated\""}, hw::HwConfig{}}),
               InputError);
}

// ---- the configuration text and its overrides (hwmodel/hw_config.cpp)

// The message of the ConfigError that parse_hw_config throws; fails the test
// on any other exception (a toml++ parse_error escaped here once) or none.
std::string config_error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    hw::parse_hw_config(text, "hw.toml", overrides);
  } catch (const hw::ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a ConfigError: " << typeid(e).name() << ": " << e.what();
    return "";
  }
  ADD_FAILURE() << "no error for " << text << " with " << overrides.size() << " overrides";
  return "";
}

TEST(HwConfigText, OverridesThatAreNotTomlAreConfigErrorsNamingThem) {
  // Keys no TOML document can hold; values that broke the old fallback
  // (the text wrapped in """...""" and parsed again, uncaught).
  for (const std::string o : {"a b=1", "a]b=1", "[memory]=1", "pipe\nlines=4", "memory.t_cl\n=3", "=4", " =4",
                              ".pipelines=4", "memory..t_cl=3", "memory.=3", "#x=1", "\"pipelines\"=4",
                              "memory.layout=x\"\"\"y", "memory.layout=\"\"\"\"\"\"\"", "pipelines=4\\"}) {
    const std::string msg = config_error_of("", {o});
    EXPECT_NE(msg.find("override \"" + quote_input(o) + "\""), std::string::npos) << o << ": " << msg;  // escaped
  }
  EXPECT_EQ(config_error_of("", {"pipelines"}), "override \"pipelines\": expected key=value");
  EXPECT_EQ(config_error_of("", {"memory..t_cl=3"}), "override \"memory..t_cl=3\": empty key or key part before '='");
  EXPECT_NE(config_error_of("", {"memory.layout=\xff"}).find("memory.layout: override \"memory.layout=\\xff\": the value is "
                                                             "not valid UTF-8"),
            std::string::npos);
}

TEST(HwConfigText, AnOverrideSetsItsOwnKeyOnly) {
  // "x = VALUE" holding more than x is not a TOML value: the text is a
  // string, which an integer key refuses (it used to set memory.t_cl too).
  const std::string msg = config_error_of("", {"pipelines=4\nmemory.t_cl=9"});
  EXPECT_EQ(msg.rfind("pipelines: override", 0), 0u) << msg;
  EXPECT_NE(msg.find("expected an integer"), std::string::npos) << msg;
  EXPECT_NE(config_error_of("", {"memory.t_cl=3\n[x]"}).find("memory.t_cl"), std::string::npos);
  // What overrides may look like: spaces, bare strings, inline tables.
  const hw::HwConfig c = hw::parse_hw_config("", "hw.toml",
                                             {" memory . t_cl = 4 ", "memory.layout= linear", "memory={t_rcd=5, ddr=false}",
                                              "stall_rate=0.25", "memory.layout=\"blocked\""});
  EXPECT_EQ(c.memory.t_cl, 4u);
  EXPECT_EQ(c.memory.t_rcd, 5u);
  EXPECT_EQ(c.memory.layout, hw::VoxelLayout::Blocked);
  EXPECT_EQ(c.stall_rate, 0.25);
}

TEST(HwConfigText, IntegersAreNeverWrappedIntoRange) {
  EXPECT_NE(config_error_of("pipelines = 4294967300\n").find("pipelines: hw.toml: 4294967300 is too large (at most "
                                                             "2147483647)"),
            std::string::npos);
  EXPECT_NE(config_error_of("", {"memory.modules=4294967300"}).find("memory.modules: override"), std::string::npos);
  EXPECT_NE(config_error_of("", {"memory.t_refi=4294967296"}).find("is too large (at most 4294967295)"),
            std::string::npos);
  EXPECT_NE(config_error_of("", {"memory.banks=-4"}).find("must not be negative"), std::string::npos);
  // A float is not converted (toml++ would, with undefined behaviour past int64).
  EXPECT_EQ(config_error_of("watchdog_cycles = -79863e30\n"), "watchdog_cycles: hw.toml: expected an integer");
  EXPECT_EQ(config_error_of("", {"pipelines=4.0"}), "pipelines: override \"pipelines=4.0\": expected an integer");
  EXPECT_NE(config_error_of("", {"watchdog_cycles=9223372036854775808"}).find("watchdog_cycles"), std::string::npos);
  EXPECT_EQ(hw::parse_hw_config("watchdog_cycles = 9223372036854775807\n", "hw.toml").watchdog_cycles,
            uint64_t(9223372036854775807));
}

TEST(HwConfigText, TextIsCheckedBeforeToml) {
  // Non-ASCII outside a string: toml++ 3.3.0 would reach TOML_UNREACHABLE
  // (golden/input/toml_text.h); here it is a syntax error with line and column.
  EXPECT_EQ(config_error_of("pipelines = 4\nseed = 1\xc3\x97\n"),
            "hw.toml: 2:9: non-ASCII character outside a string or comment");
  EXPECT_NE(config_error_of("", {"seed=1\xc3\x97"}).find("expected an integer"), std::string::npos);
  EXPECT_EQ(hw::parse_hw_config("# r\xc3\xa9sum\xc3\xa9\npipelines = 8\n", "hw.toml").pipelines, 8);
}

TEST(HwConfigText, RangesThatWouldHangOrAllocate) {
  // A clock ratio of 10^8 ran 10^8 memory cycles per pipeline cycle; a
  // link FIFO of 2^31 groups allocated it.
  EXPECT_EQ(config_error_of("", {"memory.mem_clock_mhz=100000", "memory.pipeline_clock_mhz=0.001"})
                .rfind("memory.mem_clock_mhz: ", 0),
            0u);
  EXPECT_NE(config_error_of("", {"memory.mem_clock_mhz=7.8"}).find("ratio must be within 1/16 .. 16"), std::string::npos);
  EXPECT_NO_THROW(hw::parse_hw_config("", "hw.toml", {"memory.mem_clock_mhz=2000"}));  // 16 x 125
  EXPECT_NE(config_error_of("", {"memory.mem_clock_mhz=2000.001"}).find("memory.mem_clock_mhz"), std::string::npos);
  EXPECT_EQ(config_error_of("", {"link_fifo_depth=2147483647"}), "link_fifo_depth: must be at most 4096, got 2147483647");
}

// The watchdog must outlast every legitimate wait: a slow memory clock and a
// high stall rate with watchdog_cycles = 100 stopped valid runs with an
// internal error ("no progress").
TEST(HwConfigText, WatchdogMustOutlastTheLongestWait) {
  EXPECT_EQ(config_error_of("", {"watchdog_cycles=100", "memory.mem_clock_mhz=7.9"}).rfind("watchdog_cycles: must be >= ", 0),
            0u);
  EXPECT_NE(config_error_of("", {"watchdog_cycles=100", "stall_rate=0.99"}).find("watchdog_cycles"), std::string::npos);
  // The machine is named, and an unknown one names the machines there are.
  const std::string arch = config_error_of("", {"architecture=\"image-order\""});
  EXPECT_NE(arch.find("architecture"), std::string::npos) << arch;
  EXPECT_NE(arch.find("object-order"), std::string::npos) << arch;
  EXPECT_NE(config_error_of("", {"architecture=4"}).find("expected a string"), std::string::npos);
  EXPECT_NE(config_error_of("", {"watchdog_cycles=99", "memory.ideal=true"}).find("must be >= 100"), std::string::npos);
  EXPECT_NE(config_error_of("", {"memory.t_rc=100000", "memory.t_rfc=100000", "memory.t_refi=300000"})
                .find("watchdog_cycles: must be >= "),
            std::string::npos);
  EXPECT_EQ(hw::HwConfig{}.min_watchdog_cycles(), 110u);  // the preset's timings: 200000 is plenty
}

// Random memory timings, clocks, depths and stall rates, each run with the
// smallest watchdog validate() accepts: never a SimError, always bit-exact.
// VPSIM_WATCHDOG_SEED and VPSIM_WATCHDOG_RUNS draw others (seeds 1-3 x
// 20000 configs, run once by hand, the same).
TEST(HwConfigText, TightestWatchdogNeverFiresOnAValidConfig) {
  const Volume vol = load_volume("builtin:noise?dims=11x7x6&bits=12");
  const FrameSetup frame = make_frame(default_scene({"view.direction=[0.3,-0.4,-1.0]", "view.width=24",
                                                     "view.height=24"}), vol);
  const Image golden = render_golden(frame, vol, 1).base_plane;
  std::mt19937 rng(std::getenv("VPSIM_WATCHDOG_SEED") ? unsigned(std::atoi(std::getenv("VPSIM_WATCHDOG_SEED"))) : 5u);
  const int runs = std::getenv("VPSIM_WATCHDOG_RUNS") ? std::atoi(std::getenv("VPSIM_WATCHDOG_RUNS")) : 60;
  auto pick = [&](unsigned lo, unsigned hi) { return std::uniform_int_distribution<unsigned>(lo, hi)(rng); };
  for (int n = 0; n < runs; ++n) {
    hw::HwConfig h;
    hw::SdramConfig& m = h.memory;
    m.layout = hw::VoxelLayout(pick(0, 2));
    h.pipelines = 1 << pick(0, 3);
    m.modules = pick(1, 6);
    m.banks = pick(1, 8);
    m.t_rcd = pick(1, 20), m.t_cl = pick(1, 20), m.t_ras = pick(1, 20), m.t_rp = pick(1, 20);
    m.t_rc = m.t_ras + m.t_rp + pick(0, 10);
    m.t_rrd = pick(1, 10), m.t_ccd = pick(1, 10), m.t_rfc = pick(1, 30);
    const unsigned late = std::max(m.t_rc, m.beat_cycles() + m.banks + m.t_rp);  // SdramConfig::validate's rule
    m.t_refi = pick(0, 3) == 0 ? 0 : late + m.t_rfc + m.t_rrd + m.t_rcd + pick(1, 100);
    m.mem_clock_mhz = 125.0 * std::pow(2.0, std::uniform_real_distribution<double>(-3.9, 3.9)(rng));
    m.queue_depth = pick(1, 16), m.return_depth = pick(1, 8), m.request_fifo_depth = pick(1, 8);
    m.response_fifo_depth = pick(1, 8);
    h.stall_rate = pick(0, 1) ? 0.0 : std::uniform_real_distribution<double>(0, 0.95)(rng);
    h.seed = n;
    h.watchdog_cycles = h.min_watchdog_cycles();
    SCOPED_TRACE(hw::hw_config_to_toml(h));
    hw::ChipResult r;
    ASSERT_NO_THROW(r = hw::simulate(h, frame, vol));
    EXPECT_EQ(diff(r.base_plane, golden), "bit-exact");
  }
}

TEST(HwConfigText, ResolvedTextRoundTrips) {
  const std::string preset = std::string(VPSIM_TESTS_DIR) + "/../hwmodel/presets/vp500.toml";
  for (const std::vector<std::string>& o : std::vector<std::vector<std::string>>{
           {}, {"memory.layout=linear", "stall_rate=0.1", "memory.mem_clock_mhz=133.333"},
           {"memory.word_bits=8", "memory.bus_bits=8", "memory.ddr=true", "memory.burst_length=8"},
           {"memory.bus_bits=64", "memory.burst_length=2", "pipelines=16", "memory.t_refi=0"}}) {
    const hw::HwConfig c = hw::load_hw_config(preset, o);
    const std::string text = hw::hw_config_to_toml(c);
    EXPECT_EQ(hw::hw_config_to_toml(hw::parse_hw_config(text, "resolved")), text);
  }
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

// docs/hwmodel.md: with ideal memory the pipelines take the (Nj+2)·G groups
// the sequencer issues per plane, plus two cycles (the gradient's last group
// of the plane and the reset of its beam FIFOs); then the compositor finishes
// the Ni·Nj rays still in its buffer, P per cycle; the first slices arrive at
// one burst request per cycle.
TEST(HwModel, CyclesMatchTheAnalyticBound) {
  for (int P : {1, 4, 8}) {
    for (const char* dir : {"view.direction=[0.2,0.3,-1.0]", "view.direction=[1.0,0.4,0.1]"}) {
      const Volume vol = load_volume("builtin:marschner-lobb?dims=40x36x32&bits=12");
      const FrameSetup f = make_frame(default_scene({dir}), vol);
      hw::HwConfig h = ideal(P);
      const hw::ChipResult r = hw::simulate(h, f, vol);
      const double G = std::ceil((f.pdims[0] + 2.0) / P);
      const double per_plane = (f.pdims[1] + 2) * G + 2;
      const double first_slices = 4.0 * f.pdims[0] * f.pdims[1] / 8.0;  // bursts of 8 voxels
      const double bound = f.planes * per_plane + std::ceil(double(f.pdims[0]) * f.pdims[1] / P) + first_slices;
      EXPECT_EQ(double(hw::cycle_bound(h, f)), bound) << "the formula of hwmodel/object_order/cycle_bound.h is the doc's";
      EXPECT_NEAR(double(r.cycles), bound, 0.05 * bound) << "P=" << P << " " << dir;
      // And the sample rate is the pipelines' except for the halo and the
      // padding of the last group (large here: 42 columns in groups of 8).
      EXPECT_GT(double(r.samples) / double(r.cycles), 0.55 * P);
    }
  }
}

TEST(HwModel, EveryBurstIsReadOnce) {
  for (auto layout : {hw::VoxelLayout::Blocked, hw::VoxelLayout::Skewed, hw::VoxelLayout::Linear}) {
    hw::HwConfig h;
    h.memory.layout = layout;
    const Volume vol = load_volume("builtin:noise?dims=21x18x15&bits=12");
    const FrameSetup f = make_frame(default_scene({"view.direction=[0.3,-0.2,1.0]"}), vol);
    const hw::ChipResult r = hw::simulate(h, f, vol);
    EXPECT_EQ(stat(r, "loader.bursts_reread"), 0) << hw::layout_name(layout);
    // Bytes read = the volume's bursts (padding words of partial bursts included).
    const hw::VoxelMapper mapper(h.memory, vol.dims);
    EXPECT_EQ(stat(r, "voxmem.bursts"), double(mapper.bursts())) << hw::layout_name(layout);
  }
}

TEST(HwModel, TooFewSliceSlotsReadBurstsAgainButStayExact) {
  hw::HwConfig h;
  h.slice_slots = 4;  // below what 2x2x2 bursts need for one pass
  const hw::ChipResult r =
      check({"builtin:noise?dims=21x18x15&bits=12", {"view.direction=[0.3,-0.2,1.0]"}, h});
  EXPECT_GT(stat(r, "loader.bursts_reread"), 0);
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

// The loader finds a slice's bursts by visiting one voxel per burst (the
// burst's first along i and j): linear bursts (8 voxels along x) with x as the
// i, the j and the principal axis, and 2x2x2 blocks, on sizes that leave
// partial bursts. A missed burst would leave a slice incomplete (watchdog).
TEST(HwModel, LoaderQueuesEveryBurstOnceWhateverTheAxes) {
  const std::string volume = "builtin:marschner-lobb?dims=37x29x21&bits=12";
  const Volume vol = load_volume(volume);
  std::vector<int> x_axis;  // the permuted axis object x became, per view
  for (auto layout : {hw::VoxelLayout::Linear, hw::VoxelLayout::Blocked}) {
    for (const char* dir : {"view.direction=[0.2,0.3,-1.0]", "view.direction=[0.3,1.0,0.2]",
                            "view.direction=[-1.0,0.4,0.1]"}) {
      hw::HwConfig h;
      h.memory.layout = layout;
      const hw::ChipResult r = check({volume, {dir, "view.width=48", "view.height=48"}, h});
      EXPECT_EQ(stat(r, "loader.bursts_reread"), 0) << hw::layout_name(layout) << " " << dir;
      EXPECT_EQ(stat(r, "voxmem.bursts"), double(hw::VoxelMapper(h.memory, vol.dims).bursts()))
          << hw::layout_name(layout) << " " << dir;
      const FrameSetup f = make_frame(default_scene({dir}), vol);
      for (int a = 0; a < 3; ++a)
        if (f.perm[size_t(a)] == 0) x_axis.push_back(a);
    }
  }
  EXPECT_EQ(x_axis, (std::vector<int>{0, 1, 2, 0, 1, 2}));
}

}  // namespace
}  // namespace vpsim
