#include "hwmodel/chip.h"

#include <algorithm>
#include <chrono>

#include "golden/input/errors.h"
#include "golden/input/toml_reader.h"
#include "hwmodel/config_error.h"
#include "hwmodel/machine.h"

namespace vpsim::hw {

void check_formats(const HwConfig& config, const FrameSetup& frame, const Volume& volume) {
  if (!(frame.formats == config.formats))
    throw ConfigError("formats", "the frame was set up with other number formats than the config's "
                                 "(make_frame(scene, volume, config.formats))");
  const arith::NumberFormat& sample = config.formats.sample;
  if (!sample.binary32() && sample.max_value() < double(volume.max_value()))
    throw ConfigError("formats.sample.format", arith::format_name(sample) + " holds at most " +
                                                   number_text(sample.max_value()) + "; the " +
                                                   std::to_string(volume.bits) + "-bit volume's samples reach " +
                                                   std::to_string(volume.max_value()));
  const arith::NumberFormat& gradient = config.formats.gradient;
  const float inv = std::max({frame.inv_spacing.x, frame.inv_spacing.y, frame.inv_spacing.z});
  const double reach = 0.5 * double(volume.max_value()) * double(inv);  // a central difference per mm
  if (!gradient.binary32() && gradient.max_value() < reach)
    throw ConfigError("formats.gradient.format", arith::format_name(gradient) + " holds at most " +
                                                     number_text(gradient.max_value()) +
                                                     "; this volume's gradient components reach " +
                                                     number_text(reach) + " per mm");
}

ChipResult simulate(const HwConfig& config, const FrameSetup& frame, const Volume& volume,
                    const std::function<void(double)>& progress, ChipObserver* observer) {
  const auto start = std::chrono::steady_clock::now();
  config.validate();
  check_formats(config, frame, volume);
  const Machine* machine = find_machine(config.architecture);
  VPSIM_CHECK(machine != nullptr);  // validate() checked the name
  ChipResult r = machine->run(config, frame, volume, progress, observer);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace vpsim::hw
