// The strict TOML reader: golden/input/toml_reader.h.
#include "golden/input/toml_reader.h"

#include <charconv>
#include <sstream>

#include "golden/input/errors.h"
#include "golden/input/quote.h"
#include "golden/input/toml_text.h"

namespace vpsim {

// ------------------------------------------------------------ text

toml::table parse_toml_text(const std::string& text, const std::string& origin) {
  try {
    return toml::parse(toml_safe_text(text), std::string_view(origin));
  } catch (const TomlTextError& e) {
    throw TomlSyntaxError{e.line, e.column, e.what};
  } catch (const toml::parse_error& e) {
    throw TomlSyntaxError{e.source().begin.line, e.source().begin.column, quote_message(e.description())};
  }
}

namespace {

std::string trim(std::string_view s) {
  const size_t b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string_view::npos ? std::string() : std::string(s.substr(b, e - b + 1));
}

}  // namespace

TomlOverride parse_override(const std::string& text) {
  const std::string label = override_label(text);
  const size_t eq = text.find('=');
  if (eq == std::string::npos) throw TomlOverrideError{"", label, "expected key=value"};
  const std::string key = trim(std::string_view(text).substr(0, eq)), raw = trim(std::string_view(text).substr(eq + 1));
  TomlOverride o;
  for (size_t b = 0;;) {
    const size_t dot = key.find('.', b);
    o.path.push_back(trim(std::string_view(key).substr(b, dot == std::string::npos ? dot : dot - b)));
    if (o.path.back().empty()) throw TomlOverrideError{"", label, "empty key or key part before '='"};
    o.dotted += (o.dotted.empty() ? "" : ".") + o.path.back();
    if (dot == std::string::npos) break;
    b = dot + 1;
  }
  try {
    o.holder = toml::parse(toml_safe_text("x = " + raw));
  } catch (const toml::parse_error&) {
  } catch (const TomlTextError&) {
  }
  if (o.holder.size() != 1 || !o.holder.contains("x")) {
    // A number TOML cannot hold is an error, not the string "1e309".
    if (const std::string why = number_out_of_range(raw); !why.empty())
      throw TomlOverrideError{o.dotted, label, why};
    // A TOML string is UTF-8: anything else could not be written back.
    if (!valid_utf8(raw)) throw TomlOverrideError{o.dotted, label, "the value is not valid UTF-8"};
    o.holder = toml::table{{"x", raw}};
  }
  return o;
}

// ------------------------------------------------------------ messages

std::string number_text(double v) {
  char buf[40];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string toml_string(const std::string& s) {
  std::ostringstream os;
  os << toml::toml_formatter{toml::value<std::string>{s}, toml::format_flags::allow_unicode_strings};
  return os.str();
}

namespace {

// One line of TOML-like text for a node, for messages.
std::string node_text(const toml::node& n) {
  if (auto* s = n.as_string()) return toml_string(s->get());
  if (auto* f = n.as_floating_point()) return number_text(f->get());
  if (auto* a = n.as_array()) {
    std::string s = "[";
    for (size_t i = 0; i < a->size(); ++i) s += (i ? ", " : "") + node_text(*a->get(i));
    return s + "]";
  }
  if (auto* t = n.as_table()) {
    std::string s = "{";
    for (auto&& [k, v] : *t) s += (s.size() > 1 ? ", " : " ") + std::string(k.str()) + " = " + node_text(v);
    return s + " }";
  }
  std::ostringstream os;  // integers, booleans, dates and times
  n.visit([&](auto&& v) { os << v; });
  return os.str();
}

size_t edit_distance(std::string_view a, std::string_view b) {  // with transpositions
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i)
    for (size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

std::pair<std::string_view, std::string_view> split_last(std::string_view path) {
  size_t dot = path.rfind('.');
  if (dot == std::string_view::npos) return {"", path};
  return {path.substr(0, dot), path.substr(dot + 1)};
}

}  // namespace

std::string describe(const toml::node& n) {
  static constexpr const char* kind[] = {"nothing", "table",   "array", "string",   "integer",
                                         "float",   "boolean", "date",  "time", "date-time"};
  return std::string(kind[static_cast<int>(n.type())]) + " " + quote_input(node_text(n), 40);
}

std::string closest_key(const std::string& unknown, const std::vector<std::string>& known) {
  // A long key is no typo (and the edit distance is quadratic in it).
  if (unknown.size() > 128) return {};
  auto [parent, leaf] = split_last(unknown);
  size_t best = std::max<size_t>(1, leaf.size() / 3) + 1;
  std::string found;
  for (const auto& k : known) {
    auto [kparent, kleaf] = split_last(k);
    size_t d = std::min(edit_distance(unknown, k), edit_distance(leaf, kleaf) + (parent != kparent));
    if (d < best) {
      best = d;
      found = k;
    }
  }
  return found;
}

// ------------------------------------------------------------ key tables

std::string Bound::text() const {
  if (hi == std::numeric_limits<double>::infinity()) return (lo_open ? "> " : ">= ") + number_text(lo);
  return "in [" + number_text(lo) + ", " + number_text(hi) + "]";
}

TomlTable TomlReader::open(const toml::table* t, std::string path) {
  records_.push_back({t, std::move(path), {}});
  return TomlTable(*this, records_.back());
}

std::string TomlReader::item(const std::string& path, size_t i) const {
  std::string s = path;
  s.push_back(bracket_index_ ? '[' : '.');
  s.append(std::to_string(i));
  if (bracket_index_) s.push_back(']');
  return s;
}

std::string TomlReader::where(const std::string& key) const {
  std::string s = quote_input(origin_);
  for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it)
    if (key == it->first || key.starts_with(it->first + ".")) {
      s += " (" + override_label(it->second) + ")";
      break;
    }
  return s + ": " + quote_input(key) + ": ";
}

void TomlReader::throw_if_any() const {
  for (const auto& r : records_) {
    if (!r.table) continue;
    for (auto&& [k, v] : *r.table) {
      if (r.used.count(k.str())) continue;
      std::string key = r.path.empty() ? std::string(k.str()) : r.path + "." + std::string(k.str());
      std::string msg = where(key) + "unknown key";
      if (std::string near = closest_key(key, known_); !near.empty()) msg += "; did you mean " + near + "?";
      fail_input(msg);
    }
  }
  if (first_error_) fail_input(*first_error_);
}

void TomlReader::fail(const std::string& key, const std::string& msg) {
  error(key, msg);
  throw_if_any();
  VPSIM_CHECK(false);
}

const toml::node* TomlTable::find(std::string_view k) {
  rec_->used.emplace(k);
  cx_->known_.push_back(key(k));
  return rec_->table ? rec_->table->get(k) : nullptr;
}

std::optional<double> TomlTable::as_number(const toml::node& n) {
  if (auto* f = n.as_floating_point()) return f->get();
  if (auto* i = n.as_integer()) return double(i->get());
  return std::nullopt;
}

std::optional<double> TomlTable::number(std::string_view k, Bound b) {
  const toml::node* n = find(k);
  if (!n) return std::nullopt;
  auto v = as_number(*n);
  if (!v || !std::isfinite(*v)) {
    error(k, std::string(v ? "expected a finite number" : "expected a number") + ", got " + describe(*n));
    return std::nullopt;
  }
  require(b.ok(*v), k, b.text(), number_text(*v));
  return v;
}

int64_t TomlTable::integer(std::string_view k, int64_t def, int64_t lo, int64_t hi) {
  auto* i = typed<int64_t>(k, "an integer");
  if (!i) return def;
  require(i->get() >= lo && i->get() <= hi, k, "an integer in " + std::to_string(lo) + ".." + std::to_string(hi),
          std::to_string(i->get()));
  return i->get();
}

int64_t TomlTable::integer_of(std::string_view k, int64_t def, std::initializer_list<int64_t> allowed) {
  int64_t v = integer(k, def, std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::max());
  std::string list;
  for (int64_t a : allowed) list += (list.empty() ? "" : ", ") + std::to_string(a);
  require(std::find(allowed.begin(), allowed.end(), v) != allowed.end(), k, "one of " + list, std::to_string(v));
  return v;
}

bool TomlTable::boolean(std::string_view k, bool def) {
  auto* b = typed<bool>(k, "a boolean (true or false)");
  return b ? b->get() : def;
}

std::string TomlTable::string(std::string_view k, std::string def, bool may_be_empty) {
  auto* s = typed<std::string>(k, "a string");
  if (!s) return def;
  require(may_be_empty || !s->get().empty(), k, "a non-empty string", "\"\"");
  return s->get();
}

std::string TomlTable::required_string(std::string_view k) {
  if (!has(k)) {
    find(k);
    error(k, "missing (required)");
    return {};
  }
  return string(k, {});
}

std::optional<std::vector<std::string>> TomlTable::strings(std::string_view k) {
  const toml::node* n = find(k);
  if (!n) return std::nullopt;
  std::vector<std::string> out;
  auto* a = n->as_array();
  if (!a) {
    error(k, "expected an array of strings, got " + describe(*n));
    return out;
  }
  for (size_t i = 0; i < a->size(); ++i) {
    if (auto* s = a->get(i)->as_string()) out.push_back(s->get());
    else cx_->error(cx_->item(key(k), i), "expected a string, got " + describe(*a->get(i)));
  }
  return out;
}

TomlTable TomlTable::table(std::string_view k) {
  const toml::node* n = find(k);
  const toml::table* t = n ? n->as_table() : nullptr;
  if (n && !t) error(k, "expected a table, got " + describe(*n));
  return cx_->open(t, key(k));
}

std::optional<std::vector<TomlTable>> TomlTable::tables(std::string_view k) {
  const toml::node* n = find(k);
  if (!n) return std::nullopt;
  std::vector<TomlTable> out;
  auto* a = n->as_array();
  if (!a) {
    error(k, "expected an array of tables, got " + describe(*n));
    return out;
  }
  for (size_t i = 0; i < a->size(); ++i) {
    std::string ki = cx_->item(key(k), i);
    if (auto* t = a->get(i)->as_table()) out.push_back(cx_->open(t, ki));
    else cx_->error(ki, "expected a table, got " + describe(*a->get(i)));
  }
  return out;
}

}  // namespace vpsim
