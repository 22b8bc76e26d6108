// The fuzz harness body for `vpsim fps` comparison-set files (fuzz_fps_set),
// shared by its libFuzzer target (tests/fuzz/fuzz_fps_set.cpp). A sibling of
// harness.h, whose contract it follows, because it needs the set reader
// (tools/fps_set.h, vpsim_fps_set) and the volume harnesses do not.
#pragma once

#include <cstdint>
#include <cstdio>
#include <set>
#include <string>

#include "tests/fuzz/harness.h"
#include "tools/fps_set.h"

namespace vpsim::fuzz {

// fuzz_fps_set: the bytes as a set file. Accepted sets must hold what the
// command relies on: entries, each named as a file, uniquely, with a
// hardware preset or file; every published figure a positive number.
inline void fps_set(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  FpsSet s;
  try {
    s = parse_set(text, "fuzz", "/fuzz/set.toml");
  } catch (const InputError& e) {
    if (verbose()) std::fprintf(stderr, "vpsim fuzz: InputError: %s\n", e.what());
    return;
  }
  if (s.entries.empty()) bug("an accepted set has no entries");
  std::set<std::string> names;
  for (const Entry& e : s.entries) {
    if (!valid_entry_name(e.name)) bug("an accepted entry name is no file name: " + e.name);
    if (!names.insert(e.name).second) bug("two accepted entries named " + e.name);
    if (e.hw.empty()) bug("an accepted entry without hw: " + e.name);
    for (const Published& p : e.published)
      if ((p.fps && !(*p.fps > 0)) || (p.samples_per_s && !(*p.samples_per_s > 0)) || (!p.fps && !p.samples_per_s))
        bug("an accepted published figure that is not a positive number: " + e.name);
  }
  if (verbose()) std::fprintf(stderr, "vpsim fuzz: set ok (%zu entries)\n", s.entries.size());
}

}  // namespace vpsim::fuzz
