// Small text helpers shared by the trace writers.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "traces/summaries/summary.h"

namespace vpsim {

inline const char* trace_version() { return vpsim_version(); }

// `v` with up to `digits` significant digits, no exponent for ordinary sizes.
inline std::string trace_number(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

// "41.3 MB", "18.4 GB" (decimal units).
inline std::string human_bytes(double bytes) {
  char b[64];
  if (bytes >= 1e9) std::snprintf(b, sizeof b, "%.1f GB", bytes / 1e9);
  else if (bytes >= 1e6) std::snprintf(b, sizeof b, "%.1f MB", bytes / 1e6);
  else std::snprintf(b, sizeof b, "%.1f kB", bytes / 1e3);
  return b;
}

// "2041 cycles", "4.47 M cycles".
inline std::string cycles_text(uint64_t n) {
  if (n < 1000000) return std::to_string(n) + " cycles";
  char b[48];
  std::snprintf(b, sizeof b, "%.3g M cycles", double(n) / 1e6);
  return b;
}

// Microseconds with 6 decimals (picoseconds), trailing zeros dropped: exact
// enough for any cycle of a frame, and short.
inline void append_us(std::string& out, double us) {
  char b[48];
  int n = std::snprintf(b, sizeof b, "%.6f", us);
  while (n > 1 && b[n - 1] == '0') --n;
  if (n > 1 && b[n - 1] == '.') --n;
  out.append(b, size_t(n));
}

}  // namespace vpsim
