// The comparison sets of `vpsim fps` (hwmodel/presets/fps/NAME.toml;
// docs/hwmodel.md "Comparison sets"): read and checked apart from the
// command, so the reader can be fuzzed (tests/fuzz/fuzz_fps_set.cpp).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace vpsim {

struct Published {
  std::optional<std::array<int, 3>> dims;  // x, y, z voxels; none = any volume
  std::optional<double> fps, samples_per_s;
  std::string tag, source;
};

struct Entry {
  std::string name, hw, volume, note;
  std::vector<std::string> hw_overrides, scene;
  std::vector<Published> published;
};

struct FpsSet {
  std::string name;  // as given to --set
  std::string path, description, volume;
  std::vector<Entry> entries;
};

// An entry name that can name a file: 1 to 64 letters, digits, '-', '_',
// '.', and not "." or "..".
bool valid_entry_name(const std::string& s);

// The set file's text, checked: through toml_safe_text before toml++
// parses it, every key known, every value of its type. `name` is as given
// to --set, `path` the file (relative names in it are resolved against its
// folder). Throws InputError naming the file and key.
FpsSet parse_set(const std::string& text, const std::string& name, const std::string& path);

// A set by name (hwmodel/presets/fps/NAME.toml) or file, read through the
// guarded input path (golden/input/input_file.h) and parse_set.
FpsSet load_set(const std::string& set);

}  // namespace vpsim
