// ConfigError: a hardware configuration value is out of range or inconsistent. It names
// the offending key ("memory.t_rcd") so the user can fix the preset or the -p override;
// the message also gives the value and the rule it broke. A config is never auto-
// corrected. It is an InputError, so the command line exits 2 on it like on any bad input.
#pragma once

#include <string>
#include <utility>

#include "golden/input/errors.h"

namespace vpsim::hw {

struct ConfigError : InputError {
  ConfigError(std::string key, const std::string& problem)
      : InputError(quote_input(key, 100) + ": " + problem), key_(std::move(key)) {}  // 100: an override_label is not cut twice
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

}  // namespace vpsim::hw
