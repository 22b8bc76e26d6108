// Comparison sets of `vpsim fps`: tools/fps_set.h.
#include "tools/fps_set.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <set>

#include "golden/volumes/builtin.h"
#include "golden/input/errors.h"
#include "golden/input/input_file.h"
#include "golden/input/quote.h"
#include "golden/input/toml_reader.h"
#include "hwmodel/preset_dir.h"

namespace vpsim {
namespace {

namespace fs = std::filesystem;

// A string naming a file, relative to the set file's folder unless absolute.
std::string relative_to(const std::string& file, const std::string& set_path) {
  if (file.empty() || fs::path(file).is_absolute()) return file;
  return (fs::path(set_path).parent_path() / file).lexically_normal().string();
}

// `s` in double quotes, escaped.
std::string in_quotes(const std::string& s) {
  std::string q = "\"";
  q += quote_input(s);
  q += '"';
  return q;
}

// A set file's list of "key=value" overrides; none when absent.
std::vector<std::string> key_values(TomlTable& t, const char* key) {
  std::vector<std::string> out = t.strings(key).value_or(std::vector<std::string>{});
  for (size_t i = 0; i < out.size(); ++i) {
    const size_t eq = out[i].find('=');
    if (eq == std::string::npos || eq == 0)
      t.reader().error(t.reader().item(t.key(key), i), "expected key=value, got \"" + quote_input(out[i]) + "\"");
  }
  return out;
}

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
    t = parse_toml_text(text, s.path);
  } catch (const TomlSyntaxError& e) {
    fail_input(quote_input(s.path) + ":" + std::to_string(e.line) + ":" + std::to_string(e.column) + ": " + e.what);
  }
  TomlReader cx(s.path, /*bracket_index=*/true);
  TomlTable top = cx.open(&t, "");
  s.description = top.string("description", "", true);
  s.volume = top.string("volume", "", true);
  if (!s.volume.empty() && !is_builtin_spec(s.volume)) s.volume = relative_to(s.volume, s.path);
  const toml::node* entries_node = top.find("entries");
  const toml::node* published = top.find("published");

  if (!entries_node) top.fail("entries", "missing: an array of { name = ..., hw = ... } tables");
  const toml::array* entries = entries_node->as_array();
  if (!entries || entries->empty()) top.fail("entries", "expected a non-empty array of { name = ..., hw = ... } tables");
  std::set<std::string> names;
  for (size_t i = 0; i < entries->size(); ++i) {
    const std::string at = cx.item("entries", i);
    const toml::table* et = entries->get(i)->as_table();
    if (!et) cx.fail(at, "expected a table { name = ..., hw = ... }");
    TomlTable e = cx.open(et, at);
    Entry x;
    x.name = e.required_string("name");
    if (!x.name.empty() && !valid_entry_name(x.name))
      e.error("name", in_quotes(x.name) + " is not a file name of letters, digits, '-', '_', '.' (64 at most)");
    else if (!x.name.empty() && !names.insert(x.name).second)
      e.error("name", in_quotes(x.name) + " names two entries");
    x.hw = e.required_string("hw");
    if (x.hw.find('/') != std::string::npos || x.hw.find(".toml") != std::string::npos)
      x.hw = relative_to(x.hw, s.path);
    x.hw_overrides = key_values(e, "hw_overrides");
    x.scene = key_values(e, "scene");
    x.volume = e.string("volume", "", true);
    if (!x.volume.empty() && !is_builtin_spec(x.volume)) x.volume = relative_to(x.volume, s.path);
    x.note = e.string("note", "", true);
    s.entries.push_back(std::move(x));
  }

  if (published) {
    const toml::array* list = published->as_array();
    if (!list) top.fail("published", "expected an array of tables ([[published]])");
    for (size_t i = 0; i < list->size(); ++i) {
      const std::string at = cx.item("published", i);
      const toml::table* ft = list->get(i)->as_table();
      if (!ft) cx.fail(at, "expected a table");
      TomlTable f = cx.open(ft, at);
      const std::string entry = f.required_string("entry");
      auto e = std::find_if(s.entries.begin(), s.entries.end(), [&](const Entry& x) { return x.name == entry; });
      if (!entry.empty() && e == s.entries.end())
        f.error("entry", in_quotes(entry) + " is not the name of an entry");
      Published pub;
      if (const toml::node* d = f.find("dims")) {
        const toml::array* a = d->as_array();
        std::array<int, 3> dims{};
        bool ok = a && a->size() == 3;
        for (size_t k = 0; ok && k < 3; ++k) {
          const toml::value<int64_t>* v = a->get(k)->as_integer();
          ok = v && v->get() >= 1 && v->get() <= 65536;
          if (ok) dims[k] = int(v->get());
        }
        if (!ok) f.error("dims", "expected [x, y, z] voxels, each an integer in 1..65536, got " + describe(*d));
        pub.dims = dims;
      }
      pub.fps = f.number("fps", above(0));
      pub.samples_per_s = f.number("samples_per_s", above(0));
      if (!f.has("fps") && !f.has("samples_per_s")) f.error("fps", "give fps or samples_per_s (or both)");
      pub.tag = f.required_string("tag");
      static const std::set<std::string> kTags = {"S", "R", "I", "?", "S/I", "R/I"};
      if (!pub.tag.empty() && !kTags.count(pub.tag))
        f.error("tag", in_quotes(pub.tag) + " is not one of S, R, I, ?, S/I, R/I");
      pub.source = f.required_string("source");
      if (e != s.entries.end()) e->published.push_back(std::move(pub));
    }
  }
  cx.throw_if_any();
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
