// The one strict reader of vpsim's TOML files (scenes, hardware configs, fps
// set files; a new kind of TOML file reads through it too): the text through
// toml_safe_text then toml++, the -p/-H override parser, and a key table that
// records every key asked for, so that a key nobody asked for is unknown and
// is reported with the nearest known key. Types are strict (an integer is no
// float, a string no number), numbers finite, integers range-checked without
// wrapping; every message is one line "ORIGIN: KEY: problem".
#pragma once

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <list>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vpsim {

// ------------------------------------------------------------ text

// A syntax error in a TOML text (1-based line and column); `what` is escaped.
struct TomlSyntaxError {
  size_t line = 0, column = 0;
  std::string what;
};

// `text` through toml_safe_text (golden/input/toml_text.h), then toml++; throws
// TomlSyntaxError.
toml::table parse_toml_text(const std::string& text, const std::string& origin);

// One "key=value" override (-p, -H, a set file's lists): the key split on
// dots (each part trimmed), never parsed as TOML; the value is TOML if
// "x = VALUE" is a TOML document holding x alone, else the text as a string.
// So no override sets a key other than its own, and none reaches toml++
// unchecked.
struct TomlOverride {
  std::vector<std::string> path;
  std::string dotted;      // the parts joined by '.'
  toml::table holder;      // {x = value}
  const toml::node& value() const { return *holder.get("x"); }
};

// Why an override was refused: its dotted key ("" when it has none), its
// override_label and the problem.
struct TomlOverrideError {
  std::string key, label, problem;
  std::string what() const { return label + ": " + problem; }
};

// Throws TomlOverrideError.
TomlOverride parse_override(const std::string& text);

// ------------------------------------------------------------ messages

// The shortest text that reads back as exactly `v` ("0.3", "1e-07", "nan").
std::string number_text(double v);
// `s` as a TOML basic string.
std::string toml_string(const std::string& s);
// "[1, 2, 3]".
template <size_t N>
std::string list_text(const std::array<double, N>& a, std::string (*fmt)(double) = number_text) {
  std::string s = "[";
  for (size_t i = 0; i < N; ++i) s += (i ? ", " : "") + fmt(a[i]);
  return s + "]";
}
// "string \"abc\"", "float 2.5", "array [1, 2]": what was found instead.
std::string describe(const toml::node& n);
// The known key most like `unknown` (a near spelling, or the same name in
// another table), or "".
std::string closest_key(const std::string& unknown, const std::vector<std::string>& known);

// ------------------------------------------------------------ key tables

// An allowed interval of numbers.
struct Bound {
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool ok(double v) const { return (lo_open ? v > lo : v >= lo) && v <= hi; }
  std::string text() const;
};
inline constexpr Bound kAny{};
inline Bound in(double lo, double hi) { return {lo, hi, false}; }
inline Bound above(double lo) { return {lo, std::numeric_limits<double>::infinity(), true}; }
inline Bound at_least(double lo) { return {lo, std::numeric_limits<double>::infinity(), false}; }

class TomlTable;

// What one read knows: where the text came from, every key looked for, and
// the problems. The problems are collected, not thrown at once, so that an
// unknown key (often the cause of other complaints) is the one reported;
// otherwise the first problem in reading order.
class TomlReader {
 public:
  // `bracket_index`: array elements are named "a[0]" (else "a.0", the
  // form an override addresses them by).
  explicit TomlReader(std::string origin, bool bracket_index = false)
      : origin_(std::move(origin)), bracket_index_(bracket_index) {}

  TomlTable open(const toml::table* t, std::string path);
  // The name of element `i` of the array at `path`.
  std::string item(const std::string& path, size_t i) const;
  // Messages about `dotted` name override `text` when it set that key.
  void overridden(std::string dotted, std::string text) { overrides_.emplace_back(std::move(dotted), std::move(text)); }

  // "ORIGIN (override ...): KEY: ".
  std::string where(const std::string& key) const;
  void error(const std::string& key, const std::string& msg) {
    if (!first_error_) first_error_ = where(key) + msg;
  }
  // Throws (fail_input) the first unknown key, else the first other problem.
  void throw_if_any() const;
  // `msg` about `key` now, unless an unknown key or an earlier problem goes first.
  [[noreturn]] void fail(const std::string& key, const std::string& msg);
  // Every dotted key looked for so far, in order (with repeats).
  const std::vector<std::string>& known() const { return known_; }

 private:
  friend class TomlTable;
  struct Record {
    const toml::table* table;
    std::string path;
    std::set<std::string, std::less<>> used;
  };
  std::string origin_;
  bool bracket_index_;
  std::vector<std::pair<std::string, std::string>> overrides_;  // dotted path, override text
  std::vector<std::string> known_;                              // every key looked for
  std::list<Record> records_;                                   // every table read (stable addresses)
  std::optional<std::string> first_error_;
};

// One TOML table (possibly absent: then every key takes its default).
class TomlTable {
 public:
  TomlTable(TomlReader& cx, TomlReader::Record& rec) : cx_(&cx), rec_(&rec) {}

  std::string key(std::string_view k) const {
    return rec_->path.empty() ? std::string(k) : rec_->path + "." + std::string(k);
  }
  bool has(std::string_view k) const { return rec_->table && rec_->table->contains(k); }
  void error(std::string_view k, const std::string& msg) { cx_->error(key(k), msg); }
  [[noreturn]] void fail(std::string_view k, const std::string& msg) { cx_->fail(key(k), msg); }
  void require(bool ok, std::string_view k, const std::string& what, const std::string& got) {
    if (!ok) error(k, "must be " + what + ", got " + got);
  }
  TomlReader& reader() { return *cx_; }

  // The node at `k`, marked as known; null when absent.
  const toml::node* find(std::string_view k);

  // A finite number (an integer or a float) within `b`; none when absent (or wrong).
  std::optional<double> number(std::string_view k, Bound b = kAny);
  double number(std::string_view k, double def, Bound b = kAny) { return number(k, b).value_or(def); }
  // An integer in lo..hi (never a float, never wrapped).
  int64_t integer(std::string_view k, int64_t def, int64_t lo, int64_t hi);
  int64_t integer_of(std::string_view k, int64_t def, std::initializer_list<int64_t> allowed);
  bool boolean(std::string_view k, bool def);
  // A string, non-empty unless `may_be_empty`.
  std::string string(std::string_view k, std::string def, bool may_be_empty = false);
  // A string that must be there (and not be empty).
  std::string required_string(std::string_view k);

  // One of the names in `list`.
  template <class E, size_t N>
  E choice(std::string_view k, E def, const std::pair<E, const char*> (&list)[N]) {
    const toml::node* n = find(k);
    if (!n) return def;
    std::string names;
    for (const auto& [e, name] : list) {
      if (n->as_string() && n->as_string()->get() == name) return e;
      names += (names.empty() ? "\"" : ", \"") + std::string(name) + "\"";
    }
    error(k, "expected one of " + names + ", got " + describe(*n));
    return def;
  }

  // An array of N finite numbers, each within `b`; none when absent (or wrong).
  template <size_t N>
  std::optional<std::array<double, N>> numbers(std::string_view k, Bound b = kAny) {
    const toml::node* n = find(k);
    if (!n) return std::nullopt;
    auto v = numbers_of<N>(*n);
    if (!v) {
      error(k, expected_numbers(N) + ", got " + describe(*n));
      return std::nullopt;
    }
    require(std::all_of(v->begin(), v->end(), [&](double x) { return b.ok(x); }), k,
            std::to_string(N) + " numbers each " + b.text(), list_text(*v));
    return v;
  }
  template <size_t N>
  std::array<double, N> numbers(std::string_view k, const std::array<double, N>& def, Bound b = kAny) {
    return numbers<N>(k, b).value_or(def);
  }

  // An array of arrays of N numbers; none when absent; `layout` names the N.
  template <size_t N>
  std::optional<std::vector<std::array<double, N>>> rows(std::string_view k, const char* layout) {
    const toml::node* n = find(k);
    if (!n) return std::nullopt;
    std::vector<std::array<double, N>> out;
    auto* a = n->as_array();
    if (!a) {
      error(k, "expected an array of " + std::string(layout) + " arrays, got " + describe(*n));
      return out;
    }
    for (size_t i = 0; i < a->size(); ++i) {
      auto v = numbers_of<N>(*a->get(i));
      if (!v) cx_->error(cx_->item(key(k), i), expected_numbers(N) + " " + layout + ", got " + describe(*a->get(i)));
      else out.push_back(*v);
    }
    return out;
  }

  // An array of strings; none when absent.
  std::optional<std::vector<std::string>> strings(std::string_view k);

  TomlTable table(std::string_view k);
  // An array of tables ([[name]]); none when absent.
  std::optional<std::vector<TomlTable>> tables(std::string_view k);

 private:
  // The value at `k` if it has type T; null when absent or (an error) of another type.
  template <class T>
  const toml::value<T>* typed(std::string_view k, const char* expected) {
    const toml::node* n = find(k);
    if (!n) return nullptr;
    const toml::value<T>* v = n->as<T>();
    if (!v) error(k, std::string("expected ") + expected + ", got " + describe(*n));
    return v;
  }
  static std::string expected_numbers(size_t n) {
    return "expected an array of " + std::to_string(n) + " finite numbers";
  }
  static std::optional<double> as_number(const toml::node& n);  // integers are numbers too
  template <size_t N>
  static std::optional<std::array<double, N>> numbers_of(const toml::node& n) {
    auto* a = n.as_array();
    if (!a || a->size() != N) return std::nullopt;
    std::array<double, N> v{};
    for (size_t i = 0; i < N; ++i) {
      auto x = as_number(*a->get(i));
      if (!x || !std::isfinite(*x)) return std::nullopt;
      v[i] = *x;
    }
    return v;
  }

  TomlReader* cx_;
  TomlReader::Record* rec_;
};

}  // namespace vpsim
