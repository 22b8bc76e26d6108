// stats.json of a hardware simulation: the headline figures with units, the
// resolved configuration's file names, and every registered statistic.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "golden/frame/frame.h"
#include "golden/volumes/volume.h"
#include "hwmodel/chip.h"
#include "hwmodel/hw_config.h"
#include "traces/images/image_quality.h"

namespace vpsim {

struct SimRun {
  std::string command, scene_source, hw_source;
  const Volume* volume = nullptr;
  const FrameSetup* frame = nullptr;
  const hw::HwConfig* config = nullptr;
  const hw::ChipResult* result = nullptr;
  std::string check;  // "bit-exact", a difference, or "not checked"
  // With fixed number formats: the final image against the binary32 golden's.
  std::optional<ImageQuality> quality;
  std::vector<std::string> outputs;
};

std::string sim_stats_json(const SimRun& run);

}  // namespace vpsim
