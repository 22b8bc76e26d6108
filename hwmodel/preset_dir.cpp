#include "hwmodel/preset_dir.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace vpsim::hw {

std::string preset_dir() {
  if (const char* env = std::getenv("VPSIM_PRESET_DIR"); env && *env) return env;
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "vpsim" / "presets";
    if (fs::is_directory(installed, ec)) return installed.string();
  }
  return VPSIM_SOURCE_PRESET_DIR;
}

}  // namespace vpsim::hw
