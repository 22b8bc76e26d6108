// Where the hardware presets (NAME.toml) and the fps comparison sets (fps/NAME.toml)
// are, so that `--hw vp500` works from an installed vpsim as from a build tree.
#pragma once

#include <string>

namespace vpsim::hw {

// In order: $VPSIM_PRESET_DIR when set and not empty; else
// <executable's folder>/../share/vpsim/presets when that folder exists (an
// installed vpsim, wherever its prefix was moved); else the source tree's
// hwmodel/presets (a build tree).
std::string preset_dir();

}  // namespace vpsim::hw
