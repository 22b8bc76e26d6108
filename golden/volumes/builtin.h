// Built-in test signals, generated on demand: "builtin:NAME?key=value&...".
// Shapes, parameters and formulas are documented in docs/volumes.md.
#pragma once

#include <string>
#include <vector>

#include "golden/volumes/volume.h"

namespace vpsim {

// True if the spec names a built-in signal (starts with "builtin:").
bool is_builtin_spec(const std::string& spec);

// Generates a built-in signal from "builtin:NAME?key=value&..." (the prefix
// may be left out). Common keys: n= (cubic size, default 41) or dims=WxHxD,
// bits= (default options.bits, else 8), spacing=sx,sy,sz (default
// options.spacing, else 1,1,1). options.max_bytes applies; options.window and
// options.raw do not. Throws InputError naming the spec on a bad name, key or
// value. source_type is "builtin", window [0, max_value].
Volume make_builtin(const std::string& spec, const VolumeLoadOptions& options = {});

// The built-in names, in help order.
std::vector<std::string> builtin_names();

// One line per built-in: name, its keys with defaults, and what it is.
std::string builtin_help();

}  // namespace vpsim
