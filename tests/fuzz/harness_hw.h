// The fuzz harness body for the hardware configuration (fuzz_hw_config),
// shared by its libFuzzer target (tests/fuzz/fuzz_hw_config.cpp) and the
// replay test (tests/fuzz_regression_test.cpp). A sibling of harness.h,
// whose contract it follows, because it needs the hardware model
// (vpsim_hwmodel) and the volume harnesses do not.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "golden/volumes/builtin.h"
#include "golden/frame/frame.h"
#include "golden/raycaster.h"
#include "golden/scene/scene.h"
#include "hwmodel/chip.h"
#include "hwmodel/config_error.h"
#include "hwmodel/hw_config.h"
#include "hwmodel/voxel_memory/voxel_memory.h"
#include "sim/clock.h"
#include "tests/fuzz/harness.h"

namespace vpsim::fuzz {

// The volume every accepted config must store and render: 8-bit (it fits
// 8- and 16-bit words), odd dims, so every layout pads bursts along x, y
// and z; small, so an input stays fast.
inline const Volume& hw_volume() {
  static const Volume v = make_builtin("builtin:noise?dims=9x6x5&seed=3");
  return v;
}

// A frame of it (an oblique view: every axis steps), and its golden base plane.
struct HwFrame {
  FrameSetup frame;
  Image golden;
};
inline const Scene& hw_frame_scene() {
  static const Scene s = default_scene({"view.width=16", "view.height=16", "view.direction=[0.3, -0.4, -1.0]"});
  return s;
}
inline const HwFrame& hw_frame() {
  static const HwFrame f = [] {
    HwFrame r;
    r.frame = make_frame(hw_frame_scene(), hw_volume());
    r.golden = render_golden(r.frame, hw_volume(), 1).base_plane;
    return r;
  }();
  return f;
}

// Whether simulating the frame under `c` is cheap (a few ms with the
// sanitizers): the frame takes a few hundred cycles at the preset's
// timings, and the longest legitimate wait (min_watchdog_cycles: slow
// memory timings and clocks, stall rates near 1) multiplies that. Slower
// configs are checked by parsing, validation and VoxelMemory only, so that
// every input stays fast (docs/reliability.md "Fuzzing").
inline bool cheap_to_simulate(const hw::HwConfig& c) { return c.min_watchdog_cycles() <= 2000; }

// Every accepted config: hw_config_to_toml re-parses to the same text, the
// config validates, VoxelMemory stores a tiny volume under it (or refuses
// it with a ConfigError), and, if cheap, the chip renders the tiny frame
// bit-exact to the golden without a SimError, even with the tightest
// watchdog validate() accepts.
inline void check_hw_config(const hw::HwConfig& c) {
  const std::string text = hw_config_to_toml(c);
  hw::HwConfig back;
  try {
    back = hw::parse_hw_config(text, "<resolved>");
  } catch (const InputError& e) {
    bug(std::string("parse_hw_config rejects hw_config_to_toml's output: ") + e.what() + "\n" + text);
  }
  if (hw_config_to_toml(back) != text) bug("hw_config_to_toml is not stable across a round trip:\n" + text);
  try {
    c.validate();
  } catch (const InputError& e) {
    bug(std::string("parse_hw_config returned a config that fails validate(): ") + e.what());
  }
  try {
    sim::Clock clock;
    hw::VoxelMemory memory(clock, c.memory, hw_volume());
  } catch (const InputError& e) {
    if (verbose()) std::fprintf(stderr, "vpsim fuzz: VoxelMemory: InputError: %s\n", e.what());
    return;  // the chip would refuse it the same way
  }
  if (!cheap_to_simulate(c)) {
    if (verbose()) std::fprintf(stderr, "vpsim fuzz: config ok, VoxelMemory ok, not simulated (slow)\n");
    return;
  }
  hw::HwConfig tight = c;
  tight.watchdog_cycles = c.min_watchdog_cycles();
  try {
    tight.validate();
  } catch (const InputError& e) {
    bug(std::string("watchdog_cycles = min_watchdog_cycles() fails validate(): ") + e.what());
  }
  // The frame and the golden in the config's number formats (binary32: the cached ones).
  HwFrame in_formats;
  const bool fixed = !c.formats.all_binary32();
  if (fixed) {
    in_formats.frame = make_frame(hw_frame_scene(), hw_volume(), c.formats);
    in_formats.golden = render_golden(in_formats.frame, hw_volume(), 1).base_plane;
  }
  const HwFrame& f = fixed ? in_formats : hw_frame();
  hw::ChipResult r;
  try {
    r = hw::simulate(tight, f.frame, hw_volume());  // a SimError escapes: a bug
  } catch (const hw::ConfigError& e) {
    if (!fixed) throw;
    if (verbose()) std::fprintf(stderr, "vpsim fuzz: formats refused for this volume: %s\n", e.what());
    return;  // a format too narrow for the volume: the one-line error of hw::check_formats
  }
  const Image& a = r.base_plane;
  const Image& g = f.golden;
  if (a.width != g.width || a.height != g.height ||
      std::memcmp(a.pixels.data(), g.pixels.data(), a.pixels.size() * sizeof a.pixels[0]) != 0)
    bug("the chip's base plane differs from the golden under:\n" + text);
  if (verbose()) std::fprintf(stderr, "vpsim fuzz: config ok, simulated: %llu cycles, bit-exact\n",
                              static_cast<unsigned long long>(r.cycles));
}

inline void parse_hw_and_check(const std::string& text, const std::vector<std::string>& overrides) {
  hw::HwConfig c;
  try {
    c = hw::parse_hw_config(text, "fuzz.toml", overrides);
  } catch (const InputError& e) {
    if (verbose()) std::fprintf(stderr, "vpsim fuzz: InputError: %s\n", e.what());
    return;
  }
  check_hw_config(c);
}

// fuzz_hw_config: TOML text and "-H key=value" overrides, split as
// fuzz_scene splits its input (harness.h text_and_overrides).
inline void hw_config(const uint8_t* data, size_t size) { text_and_overrides(data, size, parse_hw_and_check); }

}  // namespace vpsim::fuzz
