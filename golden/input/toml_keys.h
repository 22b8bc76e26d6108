// One key list for reading a TOML table and for writing it back. A table's
// keys are listed once, in KeyList<Section>::keys(io, section), each with its
// name, its type (how it is read and written) and its checks; the list is run
// with a KeyReader (reads every key through TomlTable, with its checks) or a
// KeyWriter (writes every key as TOML). So a key added to the list is read
// and written, never one without the other. A key whose read and write differ
// more than its type says is one entry with both branches:
// `if constexpr (Io::reading) ... else ...`.
#pragma once

#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "golden/input/errors.h"
#include "golden/input/toml_reader.h"

namespace vpsim {

// Specialised per table: template <class Io, class V> static void keys(Io&, V&),
// V the section or const the section.
template <class T>
struct KeyList;

// A check of one key's value, run by the reader only, when the key is read.
struct NoCheck {
  template <class T>
  void operator()(TomlTable&, std::string_view, const T&) const {}
};

// A TOML float that keeps its '.': "30.0", "0.3", "1e-07".
inline std::string toml_float(double v) {
  std::string s = number_text(v);
  if (s.find_first_of(".eni") == std::string::npos) s += ".0";
  return s;
}

class KeyReader {
 public:
  static constexpr bool reading = true;
  explicit KeyReader(TomlTable t) : t_(t) {}
  TomlTable& table() { return t_; }

  void number(std::string_view k, double& v, Bound b = kAny) { v = t_.number(k, v, b); }
  // Absent stays absent; `absent` (what absence means) is for the writer.
  void maybe_number(std::string_view k, std::optional<double>& v, Bound b, const char* /*absent*/) {
    v = t_.number(k, b);
  }
  template <class I>
  void integer(std::string_view k, I& v, int64_t lo, int64_t hi) {
    v = I(t_.integer(k, v, lo, hi));
  }
  template <class I>
  void integer_of(std::string_view k, I& v, std::initializer_list<int64_t> allowed) {
    v = I(t_.integer_of(k, v, allowed));
  }
  void boolean(std::string_view k, bool& v) { v = t_.boolean(k, v); }
  void string(std::string_view k, std::string& v) { v = t_.string(k, v); }
  template <class E, size_t N>
  void choice(std::string_view k, E& v, const std::pair<E, const char*> (&names)[N]) {
    v = t_.choice(k, v, names);
  }
  // `check(table, k, value)` runs on the value read (or the default).
  template <size_t N, class Check = NoCheck>
  void numbers(std::string_view k, std::array<double, N>& v, Bound b = kAny, Check check = {}) {
    v = t_.numbers<N>(k, v, b);
    check(t_, k, v);
  }
  // `check` runs when the key is given.
  template <size_t N, class Check = NoCheck>
  void maybe_numbers(std::string_view k, std::optional<std::array<double, N>>& v, Bound b,
                     const char* /*absent*/, Check check = {}) {
    v = t_.numbers<N>(k, b);
    if (v) check(t_, k, *v);
  }

  template <class V>
  void table(std::string_view k, V& v) {
    KeyReader sub(t_.table(k));
    KeyList<V>::keys(sub, v);
  }
  // An array of tables ([[k]]), at most `max` (`too_many` says so); when
  // absent, `absent()` (none when null).
  template <class V>
  void tables(std::string_view k, std::vector<V>& v, size_t max, const char* too_many,
              std::type_identity_t<std::vector<V> (*)()> absent) {
    auto items = t_.tables(k);
    if (!items) {
      v = absent ? absent() : std::vector<V>{};
      return;
    }
    t_.require(items->size() <= max, k, too_many, std::to_string(items->size()));
    for (TomlTable& item : *items) {
      KeyReader sub(item);
      KeyList<V>::keys(sub, v.emplace_back());
    }
  }

 private:
  TomlTable t_;
};

class KeyWriter {
 public:
  static constexpr bool reading = false;
  // `path`: the dotted name of the table written ("" at the top).
  KeyWriter(std::ostream& os, std::string path) : os_(os), path_(std::move(path)) {}

  // "k = text", in this table (so before any sub-table of it).
  void line(std::string_view k, const std::string& text) {
    VPSIM_CHECK(!past_subtables_);
    os_ << k << " = " << text << '\n';
  }

  void number(std::string_view k, double v, Bound = kAny) { line(k, toml_float(v)); }
  // Absent: "# k: absent = ABSENT" (nothing when `absent` is null).
  void maybe_number(std::string_view k, const std::optional<double>& v, Bound, const char* absent) {
    if (v) number(k, *v);
    else comment_absent(k, absent);
  }
  template <class I>
  void integer(std::string_view k, I v, int64_t, int64_t) { line(k, std::to_string(v)); }
  template <class I>
  void integer_of(std::string_view k, I v, std::initializer_list<int64_t>) { line(k, std::to_string(v)); }
  void boolean(std::string_view k, bool v) { line(k, v ? "true" : "false"); }
  void string(std::string_view k, const std::string& v) { line(k, toml_string(v)); }
  template <class E, size_t N>
  void choice(std::string_view k, E v, const std::pair<E, const char*> (&names)[N]) {
    for (const auto& [e, name] : names)
      if (e == v) return line(k, toml_string(name));
    VPSIM_CHECK(false);
  }
  template <size_t N, class Check = NoCheck>
  void numbers(std::string_view k, const std::array<double, N>& v, Bound = kAny, Check = {}) {
    line(k, list_text(v, toml_float));
  }
  template <size_t N, class Check = NoCheck>
  void maybe_numbers(std::string_view k, const std::optional<std::array<double, N>>& v, Bound,
                     const char* absent, Check = {}) {
    if (v) numbers(k, *v);
    else comment_absent(k, absent);
  }

  template <class V>
  void table(std::string_view k, const V& v) {
    os_ << "\n[" << path(k) << "]\n";
    past_subtables_ = true;
    KeyWriter sub(os_, path(k));
    KeyList<V>::keys(sub, v);
  }
  // None is "k = []" when absence means something else.
  template <class V>
  void tables(std::string_view k, const std::vector<V>& v, size_t, const char*,
              std::type_identity_t<std::vector<V> (*)()> absent) {
    if (v.empty() && absent && !absent().empty()) line(k, "[]");
    for (const V& item : v) {
      os_ << "\n[[" << path(k) << "]]\n";
      past_subtables_ = true;
      KeyWriter sub(os_, path(k));
      KeyList<V>::keys(sub, item);
    }
  }

 private:
  std::string path(std::string_view k) const {
    return path_.empty() ? std::string(k) : path_ + "." + std::string(k);
  }
  void comment_absent(std::string_view k, const char* absent) {
    if (absent) os_ << "# " << k << ": absent = " << absent << '\n';
  }

  std::ostream& os_;
  std::string path_;
  bool past_subtables_ = false;
};

}  // namespace vpsim
