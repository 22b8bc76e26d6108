// The JSON summary written next to every result: what was run, on what, with
// which frame set-up, how fast, on which host. Everything host- or time-
// dependent (date, wall time, rates, threads, machine) is under "host", so the
// rest is identical for identical runs. Keys carry their unit
// (`_s` seconds, `_per_s` per second); "descriptions" says what each counts.
#pragma once

#include <string>
#include <vector>

#include "golden/frame/frame.h"
#include "golden/raycaster.h"
#include "golden/volumes/volume.h"

namespace vpsim {

const char* vpsim_version();

// Samples per second of wall time (0 when no time was measured).
double samples_per_s(const GoldenStats& stats);

struct GoldenRun {
  std::string command;                // the command line as typed
  std::string scene_source;           // scene file, or "<default>"
  const Volume* volume = nullptr;
  const FrameSetup* frame = nullptr;
  GoldenStats stats;
  int threads = 0;                    // threads used (never 0)
  std::vector<std::string> outputs;   // file names written beside the summary
};

// Pretty-printed JSON text, newline-terminated.
std::string golden_summary_json(const GoldenRun& run);

}  // namespace vpsim
