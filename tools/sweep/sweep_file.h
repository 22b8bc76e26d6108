// The sweep file of `vpsim sweep` (docs/design-space.md): a base scene,
// volume(s) and hardware preset, and axes over scene keys (-p form) and
// hardware keys (-H form), read through the one strict TOML reader; and its
// expansion into points, each resolved to the scene and hardware it runs and
// named by a stable id. Apart from the command so that tests and the fuzz
// harness reach it without running anything.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "golden/scene/scene.h"
#include "hwmodel/hw_config.h"
#include "tools/sweep/pareto.h"

namespace vpsim::sweep {

// The most points one sweep may have (the product of its axes): the plan is
// resolved whole before anything runs, about 5 KB of resolved TOML a point.
inline constexpr size_t kMaxPoints = 10000;

// One swept value as the TOML text an override takes ("4", "30.0",
// "\"linear\"", "[1.0, 0.0, 0.0]").
struct Value {
  enum class Kind { Integer, Float, Boolean, String, Array } kind = Kind::Integer;
  std::string toml;   // as an override's value
  std::string plain;  // in a table cell: strings unquoted
};

// One key an axis moves: a scene key (-p) or a hardware key (-H), or the
// volume spec (the top-level `volume` list).
struct AxisKey {
  enum class Kind { Scene, Hw, Volume } kind = Kind::Scene;
  std::string key;  // "view.azimuth", "memory.modules"; "volume" for the volume
  std::vector<Value> values;
};

// An axis: one key, or a zipped group whose keys move together (same length).
struct Axis {
  std::vector<AxisKey> keys;
  size_t size() const { return keys.front().values.size(); }
};

struct SweepFile {
  std::string path, description;
  std::string scene;   // base scene file, resolved against the sweep file's folder; "" = the default scene
  std::string hw = "vp500";  // preset name or file (resolved like scene)
  std::string volume;        // the one volume spec when it is no axis; "" = the scene's
  std::vector<std::string> scene_overrides, hw_overrides;  // fixed, for every point
  std::vector<Axis> axes;      // outermost first; the volume list, if any, is axes[0]
  std::vector<std::string> columns;  // every swept key, in axis order: the table's columns
  size_t points = 1;           // the product of the axes' sizes
  Objectives objectives;       // [objectives]: the table's Pareto front (none: no front)
};

// The text checked and read: through toml_safe_text, every key known (the
// nearest suggested), strict types, empty axes, zero or wrong-signed steps,
// unequal zipped lengths and more than kMaxPoints refused; then every swept
// key checked against the keys of the base scene and hardware, and every
// objective against the table's numeric columns. Throws
// InputError, one line "PATH: KEY: problem".
SweepFile parse_sweep(const std::string& text, const std::string& path);
// The file through the guarded input path (golden/input/input_file.h).
SweepFile load_sweep(const std::string& path);

// Point `index` (0 <= index < points; the last axis moves fastest): its
// value of every column, its overrides (fixed first, then swept) and volume.
struct Point {
  size_t index = 0;
  std::vector<const Value*> values;  // one per column
  std::vector<std::string> scene_overrides, hw_overrides;
  std::string volume;  // "" = the base scene's
};
Point point_at(const SweepFile& sweep, size_t index);

// A point resolved: the scene and hardware it runs, or why vpsim refuses it.
struct Resolved {
  Point point;
  std::string id;                    // 12 hex digits: a hash of what defines the run
  std::optional<std::string> refused;  // the one-line reason; then no scene or config
  Scene scene;
  hw::HwConfig config;
  std::string scene_toml, hw_toml;  // resolved, as `vpsim run` writes them
};
// Never throws InputError: a refused point says why. The id hashes the
// resolved scene TOML, the resolved hardware TOML and the volume spec (for a
// refused point, the overrides and volume it was given).
Resolved resolve(const SweepFile& sweep, size_t index);

// FNV-1a 64 of `text` as 12 hex digits.
std::string short_hash(const std::string& text);

}  // namespace vpsim::sweep
