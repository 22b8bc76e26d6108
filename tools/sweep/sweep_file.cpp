// The sweep file and its points: tools/sweep/sweep_file.h.
#include "tools/sweep/sweep_file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <set>
#include <tuple>

#include "golden/input/errors.h"
#include "golden/input/input_file.h"
#include "golden/input/quote.h"
#include "golden/input/toml_keys.h"
#include "golden/input/toml_reader.h"
#include "golden/volumes/builtin.h"

namespace vpsim::sweep {
namespace {

namespace fs = std::filesystem;

// A file the sweep names, against the sweep file's folder unless absolute;
// made absolute, so that the points' ids (which hash the file names) do not
// depend on the directory the sweep was started from.
std::string beside(const std::string& sweep_path, const std::string& file) {
  if (file.empty() || fs::path(file).is_absolute()) return file;
  return (fs::absolute(sweep_path).parent_path() / file).lexically_normal().string();
}

bool names_file(const std::string& hw) {
  return hw.find('/') != std::string::npos || hw.find(".toml") != std::string::npos;
}

// A scalar (or an array of scalars) as an override value; none for a table.
std::optional<Value> value_of(const toml::node& n) {
  Value v;
  if (auto* i = n.as_integer()) {
    v.kind = Value::Kind::Integer;
    v.toml = std::to_string(i->get());
  } else if (auto* f = n.as_floating_point()) {
    v.kind = Value::Kind::Float;
    v.toml = toml_float(f->get());
  } else if (auto* b = n.as_boolean()) {
    v.kind = Value::Kind::Boolean;
    v.toml = b->get() ? "true" : "false";
  } else if (auto* s = n.as_string()) {
    v.kind = Value::Kind::String;
    v.toml = toml_string(s->get());
    v.plain = s->get();
    return v;
  } else if (auto* a = n.as_array()) {
    v.kind = Value::Kind::Array;
    v.toml = "[";
    for (size_t k = 0; k < a->size(); ++k) {
      auto e = value_of(*a->get(k));
      if (!e || e->kind == Value::Kind::Array) return std::nullopt;
      v.toml += (k ? ", " : "") + e->toml;
    }
    v.toml += "]";
  } else {
    return std::nullopt;
  }
  v.plain = v.toml;
  return v;
}

// The values of one key: `values = [...]`, or `from`, `to`, `step` (integers:
// an integer range; any float: a float range; `to` included when reached).
std::vector<Value> axis_values(TomlTable& t, TomlReader& cx) {
  std::vector<Value> out;
  const bool range = t.has("from") || t.has("to") || t.has("step");
  if (const toml::node* n = t.find("values")) {
    if (range) t.fail("values", "give values or from/to/step, not both");
    const toml::array* a = n->as_array();
    if (!a) t.fail("values", "expected an array of values, got " + describe(*n));
    if (a->empty()) t.fail("values", "empty axis: give at least one value");
    if (a->size() > kMaxPoints)
      t.fail("values", std::to_string(a->size()) + " values, more than the " + std::to_string(kMaxPoints) +
                           " points a sweep may have");
    for (size_t i = 0; i < a->size(); ++i) {
      auto v = value_of(*a->get(i));
      if (!v) cx.fail(cx.item(t.key("values"), i), "expected a number, boolean, string or array of them, got " +
                                                        describe(*a->get(i)));
      out.push_back(*v);
    }
    return out;
  }
  if (!range) t.fail("values", "missing: give values = [...] or from, to, step");
  const toml::node *f = t.find("from"), *to = t.find("to"), *st = t.find("step");
  for (const char* k : {"from", "to", "step"})
    if (!t.has(k)) t.fail(k, "missing: a range needs from, to and step");
  const auto number = [&](const toml::node* n, const char* k) {
    if (auto* i = n->as_integer()) return double(i->get());
    auto* x = n->as_floating_point();
    if (!x || !std::isfinite(x->get())) t.fail(k, "expected a finite number, got " + describe(*n));
    return x->get();
  };
  const auto too_many = [&](double n) {
    if (n + 1 > double(kMaxPoints))
      t.fail("step", "the range has " + number_text(std::floor(n) + 1) + " values, more than the " +
                         std::to_string(kMaxPoints) + " points a sweep may have");
  };
  if (f->as_integer() && to->as_integer() && st->as_integer()) {
    const int64_t a = f->as_integer()->get(), b = to->as_integer()->get(), s = st->as_integer()->get();
    if (s == 0) t.fail("step", "must not be 0");
    if ((b - double(a)) * double(s) < 0) t.fail("step", "goes away from `to`: from " + std::to_string(a) +
                                                             " to " + std::to_string(b) + " needs a step of the other sign");
    const long double n = ((long double)b - (long double)a) / (long double)s;
    too_many(double(n));
    for (int64_t i = 0; i <= int64_t(n); ++i) out.push_back({Value::Kind::Integer, std::to_string(a + i * s), std::to_string(a + i * s)});
    return out;
  }
  const double a = number(f, "from"), b = number(to, "to"), s = number(st, "step");
  if (s == 0) t.fail("step", "must not be 0");
  if ((b - a) * s < 0) t.fail("step", "goes away from `to`: from " + number_text(a) + " to " + number_text(b) +
                                          " needs a step of the other sign");
  const double n = std::floor((b - a) / s * (1 + 1e-12) + 1e-9);
  too_many(n);
  for (int64_t i = 0; i <= int64_t(n); ++i) {
    const std::string text = toml_float(a + double(i) * s);
    out.push_back({Value::Kind::Float, text, text});
  }
  return out;
}

AxisKey axis_key(TomlTable& t, TomlReader& cx) {
  AxisKey k;
  const bool scene = t.has("scene"), hw = t.has("hw");
  if (scene == hw) t.fail(scene ? "hw" : "scene", "give the key as scene = \"KEY\" (a -p key) or hw = \"KEY\" (a -H key), one of them");
  k.kind = scene ? AxisKey::Kind::Scene : AxisKey::Kind::Hw;
  k.key = t.required_string(scene ? "scene" : "hw");
  if (k.key.empty()) t.fail(scene ? "scene" : "hw", "must be a non-empty key");
  try {
    const TomlOverride o = parse_override(k.key + "=0");
    k.key = o.dotted;
  } catch (const TomlOverrideError& e) {
    t.fail(scene ? "scene" : "hw", "not a key: " + e.problem);
  }
  k.values = axis_values(t, cx);
  return k;
}

// Every leaf key of a TOML table, dotted ("memory.modules"; arrays' elements "a.0").
void leaf_keys(const toml::node& n, const std::string& path, std::vector<std::string>& out) {
  if (auto* t = n.as_table()) {
    for (auto&& [k, v] : *t) leaf_keys(v, path.empty() ? std::string(k.str()) : path + "." + std::string(k.str()), out);
  } else if (auto* a = n.as_array(); a && !a->empty() && a->get(0)->is_table()) {
    for (size_t i = 0; i < a->size(); ++i) leaf_keys(*a->get(i), path + "." + std::to_string(i), out);
  } else {
    out.push_back(path);
  }
}

Scene base_scene(const SweepFile& s, const std::vector<std::string>& overrides, const std::string& volume) {
  Scene scene = s.scene.empty() ? default_scene(overrides) : load_scene_file(s.scene, overrides);
  if (!volume.empty()) scene.volume.source = volume;
  return scene;
}

// Every swept key must be one the base scene or hardware reads: a misspelt
// key is bad input, not a sweep of refused points.
void check_keys(const SweepFile& s) {
  std::vector<std::string> scene_keys, hw_keys;
  try {
    scene_keys = scene_keys_asked(scene_to_toml(base_scene(s, s.scene_overrides, s.volume)));
    leaf_keys(parse_toml_text(hw::hw_config_to_toml(hw::load_hw_config(s.hw, s.hw_overrides)), "hw"), "", hw_keys);
  } catch (const TomlSyntaxError& e) {
    throw InternalError("sweep: the resolved configuration does not read back: " + e.what);
  } catch (const InputError& e) {
    fail_input(quote_input(s.path) + ": the base scene and hardware (no axis applied): " + e.what());
  }
  std::set<std::string> seen;
  for (size_t a = 0; a < s.axes.size(); ++a)
    for (const AxisKey& k : s.axes[a].keys) {
      if (k.kind == AxisKey::Kind::Volume) continue;
      const bool scene = k.kind == AxisKey::Kind::Scene;
      const std::vector<std::string>& known = scene ? scene_keys : hw_keys;
      const std::string where = quote_input(s.path) + ": axis " + std::to_string(a) + ": " + (scene ? "scene" : "hw") +
                                " key \"" + quote_input(k.key) + "\": ";
      if (std::find(known.begin(), known.end(), k.key) == known.end()) {
        const std::string near = closest_key(k.key, known);
        fail_input(where + "unknown key" + (near.empty() ? "" : "; did you mean " + near + "?"));
      }
      if (!seen.insert(k.key).second) fail_input(where + "swept twice (a key can be on one axis only)");
    }
}

// Each objective names a numeric column of the table, once.
void check_objectives(SweepFile& s, TomlReader& cx, TomlTable& t, const std::optional<std::vector<std::string>>& maximise,
                      const std::optional<std::vector<std::string>>& minimise) {
  std::vector<std::string> numeric;
  for (const Axis& a : s.axes)
    for (const AxisKey& k : a.keys)
      if (std::all_of(k.values.begin(), k.values.end(), [](const Value& v) {
            return v.kind == Value::Kind::Integer || v.kind == Value::Kind::Float;
          }))
        numeric.push_back(k.key);
  const std::vector<std::string> known = objective_columns(numeric);
  std::set<std::string> seen;
  for (const auto& [list, name, out] : {std::tuple{&maximise, "maximise", &s.objectives.maximise},
                                        std::tuple{&minimise, "minimise", &s.objectives.minimise}}) {
    if (!*list) continue;
    for (size_t i = 0; i < (*list)->size(); ++i) {
      const std::string& c = (**list)[i];
      const std::string key = cx.item(t.key(name), i);
      if (std::find(known.begin(), known.end(), c) == known.end()) {
        const std::string near = closest_key(c, known);
        cx.fail(key, "unknown column \"" + quote_input(c) + "\" (a numeric column of results.csv, without its unit" +
                         (near.empty() ? ")" : "); did you mean " + near + "?"));
      }
      if (!seen.insert(c).second) cx.fail(key, "\"" + quote_input(c) + "\" is an objective twice");
      out->push_back(c);
    }
  }
}

}  // namespace

std::string short_hash(const std::string& text) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return std::string(buf, 12);
}

SweepFile parse_sweep(const std::string& text, const std::string& path) {
  SweepFile s;
  s.path = path;
  toml::table t;
  try {
    t = parse_toml_text(text, path);
  } catch (const TomlSyntaxError& e) {
    fail_input(quote_input(path) + ":" + std::to_string(e.line) + ":" + std::to_string(e.column) + ": " + e.what);
  }
  TomlReader cx(path, /*bracket_index=*/true);
  TomlTable top = cx.open(&t, "");
  s.description = top.string("description", "", true);
  s.scene = beside(path, top.string("scene", ""));
  s.hw = top.string("hw", s.hw);
  if (names_file(s.hw)) s.hw = beside(path, s.hw);
  for (const char* k : {"scene_overrides", "hw_overrides"}) {
    std::vector<std::string> list = top.strings(k).value_or(std::vector<std::string>{});
    for (size_t i = 0; i < list.size(); ++i)
      if (list[i].find('=') == std::string::npos || list[i][0] == '=')
        cx.error(cx.item(top.key(k), i), "expected key=value, got \"" + quote_input(list[i]) + "\"");
    (k[0] == 's' ? s.scene_overrides : s.hw_overrides) = std::move(list);
  }

  // Every key of every axis table is looked for before any is checked, so
  // that a problem is never reported before an unknown key further on.
  const auto mark = [](TomlTable& t) {
    for (const char* k : {"scene", "hw", "values", "from", "to", "step"}) t.find(k);
  };
  TomlTable objectives = top.table("objectives");
  const auto maximise = objectives.strings("maximise"), minimise = objectives.strings("minimise");
  std::vector<TomlTable> axes = top.tables("axis").value_or(std::vector<TomlTable>{});
  std::vector<std::optional<std::vector<TomlTable>>> zips;
  for (TomlTable& at : axes) {
    zips.push_back(at.tables("zip"));
    if (!zips.back()) mark(at);
    else
      for (TomlTable& z : *zips.back()) mark(z);
  }

  // The volume: one spec, or a list (an axis, outermost).
  if (const toml::node* v = top.find("volume")) {
    AxisKey vk{AxisKey::Kind::Volume, "volume", {}};
    const auto spec = [&](const std::string& x) {
      return is_builtin_spec(x) ? x : beside(path, x);
    };
    if (auto* one = v->as_string()) {
      if (one->get().empty()) top.fail("volume", "must be a non-empty string");
      s.volume = spec(one->get());
    } else if (auto* list = v->as_array()) {
      if (list->empty()) top.fail("volume", "empty axis: give at least one volume");
      for (size_t i = 0; i < list->size(); ++i) {
        auto* x = list->get(i)->as_string();
        if (!x || x->get().empty()) cx.fail(cx.item("volume", i), "expected a volume spec, got " + describe(*list->get(i)));
        vk.values.push_back({Value::Kind::String, toml_string(spec(x->get())), spec(x->get())});
      }
      if (vk.values.size() > kMaxPoints) top.fail("volume", "more volumes than the " + std::to_string(kMaxPoints) + " points a sweep may have");
      s.axes.push_back({{std::move(vk)}});
    } else {
      top.fail("volume", "expected a volume spec or an array of them, got " + describe(*v));
    }
  }

  for (size_t a = 0; a < axes.size(); ++a) {
    TomlTable& at = axes[a];
    Axis axis;
    if (zips[a]) {
      if (zips[a]->empty()) at.fail("zip", "empty: a zipped group needs at least one key");
      for (TomlTable& z : *zips[a]) axis.keys.push_back(axis_key(z, cx));
      for (size_t k = 1; k < axis.keys.size(); ++k)
        if (axis.keys[k].values.size() != axis.keys[0].values.size())
          cx.fail(cx.item(at.key("zip"), k), "has " + std::to_string(axis.keys[k].values.size()) +
                                                 " values, the group's first key " +
                                                 std::to_string(axis.keys[0].values.size()) + ": zipped keys move together");
    } else {
      axis.keys.push_back(axis_key(at, cx));
    }
    s.axes.push_back(std::move(axis));
  }
  cx.throw_if_any();

  for (const Axis& a : s.axes) {
    if (a.size() > kMaxPoints / s.points)
      fail_input(quote_input(path) + ": axis: the sweep has more than the " + std::to_string(kMaxPoints) +
                 " points it may have (the product of its axes' lengths)");
    s.points *= a.size();
    for (const AxisKey& k : a.keys) s.columns.push_back(k.key);
  }
  check_keys(s);
  check_objectives(s, cx, objectives, maximise, minimise);
  return s;
}

SweepFile load_sweep(const std::string& path) {
  return parse_sweep(read_input_file(path, path, kMaxTextFileBytes, "sweep files"), path);
}

Point point_at(const SweepFile& s, size_t index) {
  VPSIM_CHECK_LT(index, s.points);
  Point p;
  p.index = index;
  p.scene_overrides = s.scene_overrides;
  p.hw_overrides = s.hw_overrides;
  p.volume = s.volume;
  std::vector<size_t> at(s.axes.size());
  size_t rest = index;
  for (size_t a = s.axes.size(); a-- > 0;) {
    at[a] = rest % s.axes[a].size();
    rest /= s.axes[a].size();
  }
  for (size_t a = 0; a < s.axes.size(); ++a)
    for (const AxisKey& k : s.axes[a].keys) {
      const Value& v = k.values[at[a]];
      p.values.push_back(&v);
      if (k.kind == AxisKey::Kind::Volume) p.volume = v.plain;
      else (k.kind == AxisKey::Kind::Scene ? p.scene_overrides : p.hw_overrides).push_back(k.key + "=" + v.toml);
    }
  return p;
}

Resolved resolve(const SweepFile& s, size_t index) {
  Resolved r;
  r.point = point_at(s, index);
  try {
    r.scene = base_scene(s, r.point.scene_overrides, r.point.volume);
    r.config = hw::load_hw_config(s.hw, r.point.hw_overrides);
    r.scene_toml = scene_to_toml(r.scene);
    r.hw_toml = hw::hw_config_to_toml(r.config);
    r.id = short_hash(r.scene_toml + "\n#--hw\n" + r.hw_toml + "\n#--volume\n" + r.scene.volume.source);
  } catch (const InputError& e) {  // hw::ConfigError too
    r.refused = e.what();
    std::string given = "refused\n" + s.scene + "\n" + s.hw + "\n" + r.point.volume;
    for (const auto& o : r.point.scene_overrides) given += "\n-p " + o;
    for (const auto& o : r.point.hw_overrides) given += "\n-H " + o;
    r.id = short_hash(given);
  }
  return r;
}

}  // namespace vpsim::sweep
