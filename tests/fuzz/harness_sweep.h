// The fuzz harness body for `vpsim sweep` files (fuzz_sweep), shared by its
// libFuzzer target (tests/fuzz/fuzz_sweep.cpp) and the replay of its seeds in
// tests/sweep_test.cpp. A sibling of harness.h, whose contract it follows,
// because it needs the sweep reader (tools/sweep/sweep_file.h, vpsim_sweep).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "tests/fuzz/harness.h"
#include "tools/sweep/sweep_file.h"

namespace vpsim::fuzz {

// fuzz_sweep: the bytes as a sweep file. An accepted sweep must hold what the
// command relies on: 1 to kMaxPoints points, the product of its axes; no
// empty axis; zipped keys of one length; a column per swept key; its first
// and last points resolved (or refused with a reason) without an exception.
inline void sweep_file(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  sweep::SweepFile s;
  try {
    s = sweep::parse_sweep(text, "/fuzz/sweep.toml");
  } catch (const InputError& e) {
    if (verbose()) std::fprintf(stderr, "vpsim fuzz: InputError: %s\n", e.what());
    return;
  }
  if (s.points < 1 || s.points > sweep::kMaxPoints) bug("an accepted sweep of " + std::to_string(s.points) + " points");
  size_t product = 1, keys = 0;
  for (const sweep::Axis& a : s.axes) {
    if (a.keys.empty() || a.size() == 0) bug("an accepted empty axis");
    for (const sweep::AxisKey& k : a.keys)
      if (k.values.size() != a.size()) bug("zipped keys of different lengths: " + k.key);
    product *= a.size();
    keys += a.keys.size();
  }
  if (product != s.points) bug("points are not the product of the axes");
  if (keys != s.columns.size()) bug("a column per swept key");
  for (size_t i : {size_t(0), s.points - 1}) {
    const sweep::Resolved r = sweep::resolve(s, i);
    if (r.point.values.size() != s.columns.size()) bug("a point without a value per column");
    if (r.id.size() != 12) bug("an id of " + std::to_string(r.id.size()) + " characters");
    if (r.refused && (r.refused->empty() || r.refused->find('\n') != std::string::npos))
      bug("a refusal that is not one line");
  }
  if (verbose()) std::fprintf(stderr, "vpsim fuzz: sweep ok (%zu points)\n", s.points);
}

}  // namespace vpsim::fuzz
