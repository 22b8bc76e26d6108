// A Python value (a dict of a scene or a hardware config, or an override's
// value) as TOML text, so that it reaches vpsim through the same parsers and
// checks as a file does. Scalars, lists and dicts only: anything else is an
// InputError naming the key.
#pragma once

#include <pybind11/pybind11.h>

#include <string>
#include <vector>

namespace vpsim::python {

// `dict` as a TOML document ("key = value" lines; nested dicts inline).
std::string toml_document(const pybind11::dict& dict, const std::string& what);
// One value as TOML ("4", "2.5", "\"linear\"", "[1.0, 0.0]", "{a = 1}").
std::string toml_value(const pybind11::handle& v, const std::string& key);
// Overrides given as a list of "key=value" strings (as -p/-H take them) or a
// dict {key: value} (each value typed as Python types it: "128" is a string).
std::vector<std::string> overrides(const pybind11::object& given, const std::string& what);

}  // namespace vpsim::python
