// A VCD reader and checker of the tests' own (not vpsim's writer): parses the
// header and the value changes, and lists every rule a file breaks.
//
// Rules for any file: $timescale present and valid (1|10|100 s|ms|us|ns|ps|fs);
// $scope/$upscope balanced; every $var with a positive width, an identifier and a
// reference; time stamps strictly increasing, the first one #0, before the
// initial $dumpvars; every change names a declared identifier; scalar changes
// only for 1-bit variables; vector values of 0/1/x/z no longer than the width.
// Strict (vpsim's own files): $date and $version present; one $dumpvars, right
// after #0, with every variable exactly once; no change repeats a value.
#pragma once

#include <cctype>
#include <cstdint>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace vpsim::test {

struct VcdVar {
  std::string name;  // scopes and reference joined by '.'
  std::string type;
  unsigned width = 0;
};

struct VcdFile {
  std::string timescale;
  bool has_date = false, has_version = false;
  std::string comment;
  std::map<std::string, VcdVar> vars;  // by identifier
  std::vector<std::string> names;      // in declaration order
  // Per variable name: (time, value) in order; values normalized (vectors without leading zeros).
  std::map<std::string, std::vector<std::pair<uint64_t, std::string>>> changes;
  uint64_t last_time = 0;
  std::vector<std::string> errors;
};

inline std::string normalize_vector(const std::string& v) {
  const size_t nz = v.find_first_not_of('0');
  return nz == std::string::npos ? "0" : v.substr(nz);
}

inline VcdFile read_vcd(const std::string& text, bool strict) {
  VcdFile f;
  std::istringstream in(text);
  std::vector<std::string> tok;
  for (std::string t; in >> t;) tok.push_back(t);
  size_t i = 0;
  auto error = [&](const std::string& e) {
    if (f.errors.size() < 20) f.errors.push_back(e);
  };
  auto until_end = [&](const std::string& what) {
    std::string s;
    while (i < tok.size() && tok[i] != "$end") s += (s.empty() ? "" : " ") + tok[i++];
    if (i == tok.size()) error(what + " without $end");
    ++i;
    return s;
  };
  // ---- header
  std::vector<std::string> scopes;
  bool definitions_end = false;
  while (i < tok.size() && !definitions_end) {
    const std::string k = tok[i++];
    if (k == "$date") f.has_date = true, until_end(k);
    else if (k == "$version") f.has_version = true, until_end(k);
    else if (k == "$comment") f.comment += until_end(k) + "\n";
    else if (k == "$timescale") {
      f.timescale = until_end(k);
      std::string num, unit;
      for (char c : f.timescale)
        if (std::isdigit(static_cast<unsigned char>(c))) num += c;
        else if (c != ' ') unit += c;
      if ((num != "1" && num != "10" && num != "100") ||
          (unit != "s" && unit != "ms" && unit != "us" && unit != "ns" && unit != "ps" && unit != "fs"))
        error("bad $timescale '" + f.timescale + "'");
    } else if (k == "$scope") {
      const std::string s = until_end(k);
      const size_t sp = s.find(' ');
      if (sp == std::string::npos) error("$scope without a type and name: " + s);
      scopes.push_back(s.substr(sp + 1));
    } else if (k == "$upscope") {
      until_end(k);
      if (scopes.empty()) error("$upscope without $scope");
      else scopes.pop_back();
    } else if (k == "$var") {
      std::istringstream v(until_end(k));
      VcdVar var;
      std::string id, ref;
      long width = 0;
      if (!(v >> var.type >> width >> id >> ref) || width <= 0) {
        error("malformed $var");
        continue;
      }
      var.width = unsigned(width);
      for (const std::string& s : scopes) var.name += s + ".";
      var.name += ref;
      if (f.vars.count(id)) error("identifier " + id + " declared twice");
      f.vars[id] = var;
      f.names.push_back(var.name);
    } else if (k == "$enddefinitions") {
      until_end(k);
      definitions_end = true;
    } else {
      error("unexpected header token '" + k + "'");
      until_end(k);
    }
  }
  if (!definitions_end) error("no $enddefinitions");
  if (!scopes.empty()) error("unclosed $scope");
  if (f.timescale.empty()) error("no $timescale");
  if (strict && !f.has_date) error("no $date");
  if (strict && !f.has_version) error("no $version");
  if (f.vars.empty()) error("no $var");

  // ---- value changes
  bool have_time = false, in_dump = false;
  int dumps = 0;
  std::map<std::string, int> dumped;
  std::map<std::string, std::string> value;  // by identifier
  uint64_t time = 0;
  auto change = [&](const std::string& id, const std::string& v, bool vector) {
    auto it = f.vars.find(id);
    if (it == f.vars.end()) return error("change of undeclared identifier '" + id + "'");
    if (!have_time) return error("value change before the first time stamp");
    const VcdVar& var = it->second;
    if (!vector && var.width != 1) error("scalar change of " + std::to_string(var.width) + "-bit " + var.name);
    if (vector && v.size() > var.width)
      error("value " + v + " wider than " + std::to_string(var.width) + "-bit " + var.name);
    for (char c : v)
      if (c != '0' && c != '1' && c != 'x' && c != 'z' && c != 'X' && c != 'Z') error("bad value digit in " + v);
    const std::string n = vector ? normalize_vector(v) : v;
    if (in_dump) ++dumped[id];
    auto& list = f.changes[var.name];
    if (!in_dump && strict && value.count(id) && value[id] == n)
      error("repeated value " + n + " of " + var.name + " at #" + std::to_string(time));
    value[id] = n;
    if (!list.empty() && list.back().first == time) list.back().second = n;
    else if (list.empty() || list.back().second != n) list.push_back({time, n});
  };
  while (i < tok.size()) {
    const std::string t = tok[i++];
    if (t[0] == '#') {
      uint64_t v = 0;
      try {
        v = std::stoull(t.substr(1));
      } catch (...) {
        error("bad time " + t);
      }
      if (!have_time && v != 0) error("first time stamp is " + t + ", not #0");
      if (have_time && v <= time) error("time " + t + " not after #" + std::to_string(time));
      have_time = true;
      time = v;
    } else if (t == "$dumpvars" || t == "$dumpall" || t == "$dumpon" || t == "$dumpoff") {
      if (!have_time) error(t + " before #0");
      if (t == "$dumpvars") {
        ++dumps;
        if (strict && time != 0) error("$dumpvars not at #0");
      }
      in_dump = true;
    } else if (t == "$end") {
      if (!in_dump) error("stray $end");
      in_dump = false;
    } else if (t == "$comment") {
      until_end(t);
    } else if (t[0] == 'b' || t[0] == 'B') {
      if (i == tok.size()) return error("vector value without identifier"), f;
      change(tok[i++], t.substr(1), true);
    } else if (t[0] == 'r' || t[0] == 'R') {
      if (i == tok.size()) return error("real value without identifier"), f;
      const std::string id = tok[i++];
      if (!f.vars.count(id)) error("change of undeclared identifier '" + id + "'");
    } else if (std::string("01xzXZ").find(t[0]) != std::string::npos) {
      change(t.substr(1), t.substr(0, 1), false);
    } else {
      error("unexpected token '" + t + "'");
    }
  }
  if (!have_time) error("no time stamp");
  if (dumps == 0) error("no $dumpvars");
  if (strict) {
    if (dumps != 1) error(std::to_string(dumps) + " $dumpvars blocks");
    for (const auto& [id, var] : f.vars)
      if (dumped[id] != 1) error(var.name + " is in $dumpvars " + std::to_string(dumped[id]) + " times");
  }
  f.last_time = time;
  return f;
}

// ∫ value dt / period over [0, end): for counters shown as per-cycle increases,
// the total count.
inline uint64_t integrate(const std::vector<std::pair<uint64_t, std::string>>& changes, uint64_t end,
                          uint64_t period) {
  uint64_t sum = 0;
  for (size_t k = 0; k < changes.size(); ++k) {
    const uint64_t t1 = k + 1 < changes.size() ? changes[k + 1].first : end;
    const uint64_t v = std::stoull(changes[k].second, nullptr, 2);
    sum += v * ((t1 - changes[k].first) / period);
  }
  return sum;
}

}  // namespace vpsim::test
