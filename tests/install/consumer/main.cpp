// Renders a small frame with the golden raycaster and simulates it on the vp500
// preset through the installed library, and compares the two base planes bit
// for bit: the documented C++ API from outside the tree.
#include <cstdio>
#include <cstring>

#include "golden/frame/frame.h"
#include "golden/raycaster.h"
#include "golden/scene/scene.h"
#include "hwmodel/chip.h"
#include "hwmodel/hw_config.h"

int main() {
  using namespace vpsim;
  const Scene scene = default_scene({"volume.source=builtin:marschner-lobb?n=24&bits=12", "view.width=48",
                                     "view.height=48"});
  const Volume volume = load_scene_volume(scene);
  const FrameSetup frame = make_frame(scene, volume);
  const GoldenResult golden = render_golden(frame, volume, 1);
  const hw::ChipResult chip = hw::simulate(hw::load_hw_config("vp500"), frame, volume);
  const auto& a = golden.base_plane.pixels;
  const auto& b = chip.base_plane.pixels;
  const bool same = a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
  std::printf("consumer: %llu cycles, %s\n", static_cast<unsigned long long>(chip.cycles),
              same ? "bit-exact" : "DIFFERENT");
  return same && chip.cycles > 0 ? 0 : 1;
}
