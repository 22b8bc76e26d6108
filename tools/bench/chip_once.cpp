// One frame of the hardware model, for profilers and for comparing builds:
// prints the cycle count, the host time of the simulation and a hash of the
// base plane's bits. It links no image library, so valgrind's cachegrind and
// callgrind can run it (vpsim cannot: OpenImageIO loads libhwy, whose start-up
// uses rdtscp, which valgrind does not decode), and its instruction count is
// a speed measure that does not depend on what else the host is running.
// With PRESET "golden" it renders the same frame with the golden raycaster on
// one thread instead, so both sides of sim/golden can be counted the same way
// (callgrind: --toggle-collect='vpsim::render_golden*').
// Run: build/tools/chip_once [PRESET|golden|golden@PRESET [VOLUME [key=value ...]]]
//   (golden@PRESET: in that preset's number formats, e.g. golden@vp500-fixed)
//   valgrind --tool=cachegrind --cache-sim=no build/tools/chip_once vp500 'builtin:shepp-logan?n=64&bits=12'
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "golden/frame/frame.h"
#include "golden/raycaster.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"
#include "hwmodel/chip.h"
#include "hwmodel/hw_config.h"

int main(int argc, char** argv) {
  using namespace vpsim;
  try {
    const std::string preset = argc > 1 ? argv[1] : "vp500";
    const std::string spec = argc > 2 ? argv[2] : "builtin:shepp-logan?n=128&bits=12";
    std::vector<std::string> overrides(argv + std::min(argc, 3), argv + argc);
    const Volume volume = load_volume(spec);
    // "golden" renders in the vp500 preset's number formats, "golden@NAME" in preset NAME's.
    const bool golden = preset.rfind("golden", 0) == 0;
    const size_t at = preset.find('@');
    const hw::HwConfig config =
        hw::load_hw_config(!golden ? preset : at == std::string::npos ? "vp500" : preset.substr(at + 1), overrides);
    const FrameSetup frame = make_frame(default_scene(), volume, config.formats);
    const auto hash_of = [](const auto& pixels) {
      uint64_t hash = 1469598103934665603ull;  // FNV-1a over the pixels' bytes
      const auto* bytes = reinterpret_cast<const unsigned char*>(pixels.data());
      for (size_t i = 0; i < pixels.size() * sizeof(pixels[0]); ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
      return (unsigned long long)hash;
    };
    if (golden) {
      const auto start = std::chrono::steady_clock::now();
      const GoldenResult g = render_golden(frame, volume, 1);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf("golden  samples %llu  rendered in %.3f s  base plane %016llx\n",
                  (unsigned long long)g.stats.samples, s, hash_of(g.base_plane.pixels));
      return 0;
    }
    const hw::ChipResult r = hw::simulate(config, frame, volume);
    std::printf("cycles %llu  samples %llu  simulated in %.3f s  base plane %016llx\n",
                (unsigned long long)r.cycles, (unsigned long long)r.samples, r.wall_s, hash_of(r.base_plane.pixels));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "chip_once: %s\n", e.what());
    return 1;
  }
}
