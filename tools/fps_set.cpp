// Comparison sets of `vpsim fps`: tools/fps_set.h.
#include "tools/fps_set.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <set>

#include "golden/builtin.h"
#include "golden/errors.h"
#include "golden/input_file.h"
#include "golden/quote.h"
#include "golden/toml_text.h"
#include "hwmodel/preset_dir.h"

namespace vpsim {
namespace {

namespace fs = std::filesystem;

// A string naming a file, relative to the set file's folder unless absolute.
std::string relative_to(const std::string& file, const std::string& set_path) {
  if (file.empty() || fs::path(file).is_absolute()) return file;
  return (fs::path(set_path).parent_path() / file).lexically_normal().string();
}

class SetReader {
 public:
  explicit SetReader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    fail_input(quote_input(path_) + ": " + quote_input(key) + ": " + problem);
  }

  void only_keys(const toml::table& t, const std::string& where, std::initializer_list<const char*> allowed) const {
    for (const auto& [k, v] : t) {
      const std::string key(k.str());
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        fail(where + key, "unknown key (expected one of: " + list + ")");
      }
    }
  }

  std::string string(const toml::table& t, const std::string& where, const char* key, bool required) const {
    const toml::node* n = t.get(key);
    if (!n) {
      if (required) fail(where + key, "missing (required)");
      return {};
    }
    if (!n->is_string()) fail(where + key, "expected a string");
    const std::string s = *n->value<std::string>();
    if (required && s.empty()) fail(where + key, "must not be empty");
    return s;
  }

  std::vector<std::string> strings(const toml::table& t, const std::string& where, const char* key) const {
    std::vector<std::string> out;
    const toml::node* n = t.get(key);
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(where + key, "expected an array of \"key=value\" strings");
    for (size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = *a->get(i);
      const std::string at = where + key + "[" + std::to_string(i) + "]";
      if (!e.is_string()) fail(at, "expected a \"key=value\" string");
      const std::string s = *e.value<std::string>();
      const size_t eq = s.find('=');
      if (eq == std::string::npos || eq == 0) fail(at, "expected key=value, got \"" + quote_input(s) + "\"");
      out.push_back(s);
    }
    return out;
  }

  std::optional<double> positive(const toml::table& t, const std::string& where, const char* key) const {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    const auto v = n->value<double>();
    if (!(n->is_integer() || n->is_floating_point()) || !v || !std::isfinite(*v) || !(*v > 0))
      fail(where + key, "expected a positive number");
    return *v;
  }

 private:
  std::string path_;
};

std::string set_path_of(const std::string& set) {
  if (set.find('/') == std::string::npos && set.find(".toml") == std::string::npos)
    return hw::preset_dir() + "/fps/" + set + ".toml";
  return set;
}

}  // namespace

bool valid_entry_name(const std::string& s) {
  if (s.empty() || s.size() > 64 || s == "." || s == "..") return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' ||
           c == '.';
  });
}

FpsSet parse_set(const std::string& text, const std::string& name, const std::string& path) {
  FpsSet s;
  s.name = name;
  s.path = path;
  toml::table t;
  try {
    t = toml::parse(toml_safe_text(text), std::string_view(s.path));
  } catch (const TomlTextError& e) {
    fail_input(quote_input(s.path) + ":" + std::to_string(e.line) + ":" + std::to_string(e.column) + ": " + e.what);
  } catch (const toml::parse_error& e) {
    fail_input(quote_input(s.path) + ":" + std::to_string(e.source().begin.line) + ":" +
               std::to_string(e.source().begin.column) + ": " + quote_message(e.description()));
  }
  const SetReader r(s.path);
  r.only_keys(t, "", {"description", "volume", "entries", "published"});
  s.description = r.string(t, "", "description", false);
  s.volume = r.string(t, "", "volume", false);
  if (!s.volume.empty() && !is_builtin_spec(s.volume)) s.volume = relative_to(s.volume, s.path);

  const toml::array* entries = t["entries"].as_array();
  if (!t.get("entries")) r.fail("entries", "missing: an array of { name = ..., hw = ... } tables");
  if (!entries || entries->empty()) r.fail("entries", "expected a non-empty array of { name = ..., hw = ... } tables");
  std::set<std::string> names;
  for (size_t i = 0; i < entries->size(); ++i) {
    const std::string where = "entries[" + std::to_string(i) + "].";
    const toml::table* e = entries->get(i)->as_table();
    if (!e) r.fail("entries[" + std::to_string(i) + "]", "expected a table { name = ..., hw = ... }");
    r.only_keys(*e, where, {"name", "hw", "hw_overrides", "scene", "volume", "note"});
    Entry x;
    x.name = r.string(*e, where, "name", true);
    if (!valid_entry_name(x.name))
      r.fail(where + "name", "\"" + quote_input(x.name) + "\" is not a file name of letters, digits, '-', '_', '.' (64 at most)");
    if (!names.insert(x.name).second) r.fail(where + "name", "\"" + quote_input(x.name) + "\" names two entries");
    x.hw = r.string(*e, where, "hw", true);
    if (x.hw.find('/') != std::string::npos || x.hw.find(".toml") != std::string::npos)
      x.hw = relative_to(x.hw, s.path);
    x.hw_overrides = r.strings(*e, where, "hw_overrides");
    x.scene = r.strings(*e, where, "scene");
    x.volume = r.string(*e, where, "volume", false);
    if (!x.volume.empty() && !is_builtin_spec(x.volume)) x.volume = relative_to(x.volume, s.path);
    x.note = r.string(*e, where, "note", false);
    s.entries.push_back(std::move(x));
  }

  if (const toml::node* p = t.get("published")) {
    const toml::array* list = p->as_array();
    if (!list) r.fail("published", "expected an array of tables ([[published]])");
    for (size_t i = 0; i < list->size(); ++i) {
      const std::string where = "published[" + std::to_string(i) + "].";
      const toml::table* f = list->get(i)->as_table();
      if (!f) r.fail("published[" + std::to_string(i) + "]", "expected a table");
      r.only_keys(*f, where, {"entry", "dims", "fps", "samples_per_s", "tag", "source"});
      const std::string entry = r.string(*f, where, "entry", true);
      auto e = std::find_if(s.entries.begin(), s.entries.end(), [&](const Entry& x) { return x.name == entry; });
      if (e == s.entries.end()) r.fail(where + "entry", "\"" + quote_input(entry) + "\" is not the name of an entry");
      Published pub;
      if (const toml::node* d = f->get("dims")) {
        const toml::array* a = d->as_array();
        if (!a || a->size() != 3) r.fail(where + "dims", "expected [x, y, z] voxels");
        std::array<int, 3> dims{};
        for (size_t k = 0; k < 3; ++k) {
          const auto v = a->get(k)->value<int64_t>();
          if (!a->get(k)->is_integer() || !v || *v < 1 || *v > 65536)
            r.fail(where + "dims", "expected [x, y, z] positive integers");
          dims[k] = int(*v);
        }
        pub.dims = dims;
      }
      pub.fps = r.positive(*f, where, "fps");
      pub.samples_per_s = r.positive(*f, where, "samples_per_s");
      if (!pub.fps && !pub.samples_per_s) r.fail(where + "fps", "give fps or samples_per_s (or both)");
      pub.tag = r.string(*f, where, "tag", true);
      static const std::set<std::string> kTags = {"S", "R", "I", "?", "S/I", "R/I"};
      if (!kTags.count(pub.tag)) r.fail(where + "tag", "\"" + quote_input(pub.tag) + "\" is not one of S, R, I, ?, S/I, R/I");
      pub.source = r.string(*f, where, "source", true);
      e->published.push_back(std::move(pub));
    }
  }
  return s;
}

FpsSet load_set(const std::string& set) {
  const std::string path = set_path_of(set);
  std::string text;
  try {
    text = read_input_file(path, path, kMaxTextFileBytes, "set files");
  } catch (const InputError& e) {
    const bool missing = std::string_view(e.what()).ends_with("file not found");
    // "--set NAME: PATH: problem", or "--set PATH: problem" when NAME is the path.
    fail_input("--set " + (path == set ? std::string() : quote_input(set) + ": ") + e.what() +
               (missing ? " (a set name from hwmodel/presets/fps/ or a TOML file)" : ""));
  }
  return parse_set(text, set, path);
}

}  // namespace vpsim
