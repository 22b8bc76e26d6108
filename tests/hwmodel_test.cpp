// The hardware model's base plane equals the golden's in every bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <sstream>

#include "golden/builtin.h"
#include "golden/frame.h"
#include "golden/raycaster.h"
#include "golden/scene.h"
#include "hwmodel/chip.h"
#include "hwmodel/config_error.h"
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

std::string random_direction(std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(-1, 1);
  std::ostringstream d;
  d << "view.direction=[" << uni(rng) << "," << uni(rng) << "," << uni(rng) << "]";
  return d.str();
}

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
  const std::vector<std::vector<std::string>> options = {
      {"sampling.supersampling=2"},
      {"sampling.supersampling=4", "classification.order=\"pre\""},
      {"compositing.mode=\"back-to-front\""},
      {"compositing.mode=\"mip\""},
      {"compositing.mode=\"minip\""},
      {"compositing.mode=\"lmip\"", "compositing.lmip_threshold=0.4"},
      {"classification.order=\"preintegrated\""},
      {"classification.order=\"pre\"", "sampling.supersampling=2"},
      {"sampling.interpolation=\"nearest\""},
      {"shading.enabled=false"},
      {"classification.gradient_modulation.mode=\"step\"", "classification.gradient_modulation.threshold=0.3",
       "classification.gradient_modulation.diffuse=true"},
  };
  for (const auto& o : options) {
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
      const double bound = f.planes * per_plane + double(f.pdims[0]) * f.pdims[1] / P + first_slices;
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
