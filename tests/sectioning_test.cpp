// Sectioning (hwmodel/object_order/sections.h): the base plane is the golden's in every bit
// for every section width, and the voxel memory is read once per section
// window, which is the volume plus the documented section-edge re-reads.
#include <gtest/gtest.h>

#include <numeric>
#include <random>

#include "golden/volumes/builtin.h"
#include "golden/input/errors.h"
#include "hwmodel/config_error.h"
#include "hwmodel/object_order/sections.h"
#include "hwmodel/voxel_memory/voxel_mapper.h"
#include "tests/hw_check.h"

namespace vpsim {
namespace {

std::string direction(double x, double y, double z) {
  std::ostringstream d;
  d << "view.direction=[" << x << "," << y << "," << z << "]";
  return d.str();
}

// Both signs of the shear in i (rays drifting toward higher and lower
// columns, so sections run in both orders), and a view along an axis.
const char* kViews[] = {"view.direction=[0.45,0.2,-1.0]", "view.direction=[-0.5,0.3,1.0]",
                        "view.direction=[0.0,0.0,1.0]"};

TEST(Sectioning, WidthsAndPipelineCounts) {
  for (int P : {1, 2, 4, 8})
    for (int w : {1, 5, 8, 16, 33})
      for (const char* view : kViews) {
        hw::HwConfig h;
        h.pipelines = P;
        h.section_width = w;
        check({"builtin:marschner-lobb?dims=37x23x19&bits=12", {view, "view.width=48", "view.height=48"}, h});
      }
}

TEST(Sectioning, SixPrincipalDirectionsAndRandomViews) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> uni(-1, 1);
  std::vector<std::string> views;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {1, -1}) {
      std::array<double, 3> d{0.35, -0.3, 0.25};
      d[size_t(axis)] = sign;
      views.push_back(direction(d[0], d[1], d[2]));
    }
  for (int n = 0; n < 10; ++n) views.push_back(direction(uni(rng), uni(rng), uni(rng)));
  int n = 0;
  for (const std::string& view : views) {
    hw::HwConfig h;
    h.section_width = 6 + 5 * (n % 3);
    h.memory.layout = n % 2 ? hw::VoxelLayout::Skewed : hw::VoxelLayout::Linear;
    ++n;
    check({"builtin:shepp-logan?dims=31x26x22&bits=12", {view, "view.width=48", "view.height=48"}, h});
  }
}

TEST(Sectioning, EveryModeAndOption) {
  std::vector<std::vector<std::string>> options = kModeOptions;
  options.push_back({"crop.enabled=true", "crop.preset=\"cross\"", "crop.x=[6,14]", "crop.y=[5,12]", "crop.z=[4,11]"});
  options.push_back({"clip=[{normal=[1.0,0.3,0.0],distance=1.5,thickness=4.0,falloff=2.0}]"});
  for (const auto& o : options)
    for (const char* view : {kViews[0], kViews[1]}) {
      std::vector<std::string> scene = o;
      scene.insert(scene.end(), {view, "view.width=48", "view.height=48"});
      hw::HwConfig h;
      h.section_width = 7;
      check({"builtin:marschner-lobb?dims=25x19x17&bits=12", scene, h});
    }
}

TEST(Sectioning, RandomStallsNeverChangeThePicture) {
  hw::HwConfig h;
  h.section_width = 9;
  const hw::ChipResult calm = check({"builtin:noise?dims=29x17x13&bits=12", {kViews[1]}, h});
  h.stall_rate = 0.2;
  h.seed = 7;
  const hw::ChipResult stalled = check({"builtin:noise?dims=29x17x13&bits=12", {kViews[1]}, h});
  EXPECT_GT(stalled.cycles, calm.cycles);
}

// Bursts read = for every section, the bursts holding a voxel of its window
// (columns col0 .. col0 + groups*P - 1 inside the volume); the excess over
// the volume's bursts is loader.bursts_section_edge.
TEST(Sectioning, VoxelsReadAreTheVolumePlusSectionEdges) {
  const std::string spec = "builtin:noise?dims=37x21x15&bits=12";
  const Volume vol = load_volume(spec);
  for (auto layout : {hw::VoxelLayout::Skewed, hw::VoxelLayout::Linear})
    for (const char* view : {kViews[0], kViews[1], "view.direction=[1.0,0.2,0.3]"})
      for (int w : {8, 13}) {
        hw::HwConfig h;
        h.section_width = w;
        h.memory.layout = layout;
        const FrameSetup f = make_frame(default_scene({view}), vol);
        const hw::ChipResult r = check({spec, {view}, h});
        // Voxels per burst along each permuted axis, from the mapper itself.
        const hw::VoxelMapper map(h.memory, vol.dims);
        std::array<int, 3> step{};
        for (int a = 0; a < 3; ++a) {
          std::array<int, 3> p{0, 0, 0};
          int e = 1;
          for (; e < f.pdims[size_t(a)]; e *= 2) {
            p[size_t(f.perm[size_t(a)])] = e;
            if (map.burst_of(p[0], p[1], p[2]) != map.burst_of(0, 0, 0)) break;
          }
          step[size_t(a)] = e;
        }
        const auto cdiv = [](int a, int b) { return (a + b - 1) / b; };
        double expected = 0;
        std::vector<int> planes(size_t(f.planes));
        std::iota(planes.begin(), planes.end(), 0);
        for (const hw::Section& s : hw::make_sections(f, w, h.pipelines, planes)) {
          const int lo = std::max(0, s.col0), hi = std::min(f.pdims[0] - 1, s.col0 + s.columns(h.pipelines) - 1);
          expected += double(hi / step[0] - lo / step[0] + 1) * cdiv(f.pdims[1], step[1]) * cdiv(f.pdims[2], step[2]);
        }
        const std::string what = std::string(hw::layout_name(layout)) + " " + view + " W=" + std::to_string(w);
        EXPECT_EQ(stat(r, "voxmem.bursts"), expected) << what;
        EXPECT_EQ(stat(r, "loader.bursts_reread"), 0) << what;
        EXPECT_EQ(stat(r, "loader.bursts_section_edge"), expected - double(map.bursts())) << what;
        EXPECT_GT(stat(r, "loader.bursts_section_edge"), 0) << what;
      }
}

// The slice memories hold one section's window instead of a whole beam.
TEST(Sectioning, SliceMemoriesShrinkWithTheSection) {
  const std::string spec = "builtin:noise?dims=64x20x12&bits=12";
  hw::HwConfig h;
  const hw::ChipResult full = check({spec, {kViews[0]}, h});
  h.section_width = 16;
  const hw::ChipResult cut = check({spec, {kViews[0]}, h});
  // Groups per beam: ceil((64+2)/4) = 17 without sectioning, ceil((16+3)/4) = 5 with.
  EXPECT_EQ(stat(full, "slices.bank0.storage_bits") * 5, stat(cut, "slices.bank0.storage_bits") * 17);
}

TEST(Sectioning, BadWidthIsAConfigError) {
  hw::HwConfig h;
  h.section_width = -3;
  EXPECT_THROW(h.validate(), InputError);
}


// The compositing buffer holds one section's rays: (W+1) x (Nj+1) states of
// 160 bits; the rays crossing a section edge go through the section memory
// and all come back; a slower section memory costs cycles, never bits.
TEST(Sectioning, RaysCrossSectionEdgesThroughTheSectionMemory) {
  const std::string spec = "builtin:marschner-lobb?dims=40x21x17&bits=12";
  const Volume vol = load_volume(spec);
  const FrameSetup f = make_frame(default_scene({kViews[0]}), vol);
  hw::HwConfig h;
  const hw::ChipResult full = check({spec, {kViews[0]}, h});
  EXPECT_EQ(stat(full, "compositor.ray_states.storage_bits"), double((f.pdims[0] + 1) * (f.pdims[1] + 1) * 160));
  EXPECT_EQ(stat(full, "section_memory.writes"), 0);
  h.section_width = 10;
  const hw::ChipResult cut = check({spec, {kViews[0]}, h});
  EXPECT_EQ(stat(cut, "compositor.ray_states.storage_bits"), double(11 * (f.pdims[1] + 1) * 160));
  EXPECT_GT(stat(cut, "section_memory.writes"), 0);
  EXPECT_EQ(stat(cut, "section_memory.writes"), stat(cut, "section_memory.reads"));
  h.section_memory_bits = 8;
  const hw::ChipResult slow = check({spec, {kViews[0]}, h});
  EXPECT_GT(slow.cycles, cut.cycles);
  EXPECT_GT(stat(slow, "compositing.move_waits"), stat(cut, "compositing.move_waits"));
}


// Too small is an error naming the buffer and the size the frame needs;
// exactly that size runs, and the geometry's figure is what the run used.
TEST(Sectioning, TooSmallSectionMemoryIsAnError) {
  const std::string spec = "builtin:marschner-lobb?dims=40x21x17&bits=12";
  hw::HwConfig h;
  h.section_width = 10;
  const hw::ChipResult r = check({spec, {kViews[0]}, h});
  const double needed = stat(r, "section_memory.needed_states");
  EXPECT_GT(needed, 0);
  EXPECT_EQ(stat(r, "section_memory.peak_states"), needed);
  h.section_memory_states = uint64_t(needed);
  check({spec, {kViews[0]}, h});
  h.section_memory_states = uint64_t(needed) - 1;
  try {
    check({spec, {kViews[0]}, h});
    ADD_FAILURE() << "no error";
  } catch (const hw::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("section_memory_states"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("needs " + std::to_string(uint64_t(needed))), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

// A section memory of one bit per cycle is slow, not stuck: the watchdog
// counts the compositor's ray moves as progress, with the shortest watchdog
// the configuration allows.
TEST(Sectioning, SlowSectionMemoryIsNotADeadlock) {
  hw::HwConfig h;
  h.section_width = 6;
  h.section_memory_bits = 1;
  h.watchdog_cycles = h.min_watchdog_cycles();
  EXPECT_LT(h.watchdog_cycles, 1000u);
  check({"builtin:noise?dims=20x70x12&bits=12", {kViews[0]}, h});
}

// Random widths, pipelines, section-memory speeds, stalls and views: the
// mover and the lanes never write one entry twice in a cycle (a SimError),
// and the image stays the golden's.
TEST(Sectioning, RandomSectionMemorySpeedsAndStalls) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (int n = 0; n < 16; ++n) {
    hw::HwConfig h;
    h.pipelines = 1 << (n % 4);
    h.section_width = 3 + int(rng() % 12);
    h.section_memory_bits = std::array{1, 7, 64, 512}[size_t(rng() % 4)];
    h.stall_rate = n % 3 == 0 ? 0.0 : 0.1;
    h.seed = uint64_t(n) + 1;
    h.watchdog_cycles = h.min_watchdog_cycles();
    SCOPED_TRACE("P=" + std::to_string(h.pipelines) + " W=" + std::to_string(h.section_width) +
                 " bits=" + std::to_string(h.section_memory_bits));
    check({"builtin:marschner-lobb?dims=23x17x13&bits=12", {direction(uni(rng), uni(rng), uni(rng))}, h});
  }
}

}  // namespace
}  // namespace vpsim
