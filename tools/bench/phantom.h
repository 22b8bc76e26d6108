// The benchmarks' volume: Shepp-Logan at n^3, 12-bit, generated once per size
// and kept for every benchmark of that size.
#pragma once

#include <map>
#include <string>

#include "golden/volumes/volume.h"

namespace vpsim::bench {

inline const Volume& phantom(int n) {
  static std::map<int, Volume> cache;
  auto it = cache.find(n);
  if (it == cache.end())
    it = cache.emplace(n, load_volume("builtin:shepp-logan?n=" + std::to_string(n) + "&bits=12")).first;
  return it->second;
}

}  // namespace vpsim::bench
