// Python values as TOML text: tools/python/toml_from_python.h.
#include "tools/python/toml_from_python.h"

#include "golden/input/errors.h"
#include "golden/input/quote.h"
#include "golden/input/toml_reader.h"

namespace py = pybind11;

namespace vpsim::python {
namespace {

// A bare TOML key when it may be one, else a quoted one.
std::string toml_key(const std::string& k) {
  const bool bare = !k.empty() && k.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-") ==
                                      std::string::npos;
  return bare ? k : toml_string(k);
}

std::string key_of(const py::handle& k, const std::string& where) {
  if (!py::isinstance<py::str>(k))
    fail_input(where + ": keys must be strings, got " + std::string(py::str(py::repr(k))));
  return k.cast<std::string>();
}

std::string type_name(const py::handle& v) { return std::string(py::str(v.get_type().attr("__name__"))); }

}  // namespace

std::string toml_value(const py::handle& v, const std::string& key) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v) || (!py::isinstance<py::float_>(v) && py::hasattr(v, "__index__"))) {
    try {
      return std::to_string(py::int_(v.attr("__index__")()).cast<long long>());
    } catch (const py::cast_error&) {
      fail_input(key + ": " + std::string(py::str(v)) + " is beyond a 64-bit integer");
    }
  }
  if (py::isinstance<py::float_>(v) || py::hasattr(v, "__float__")) {
    if (py::isinstance<py::str>(v)) return toml_string(v.cast<std::string>());
    const double d = py::float_(py::reinterpret_borrow<py::object>(v)).cast<double>();
    // number_text is the shortest text that reads back as d; TOML wants a point or exponent.
    std::string t = number_text(d);
    if (t.find_first_of(".eEn") == std::string::npos) t += ".0";
    return t;
  }
  if (py::isinstance<py::str>(v)) return toml_string(v.cast<std::string>());
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::string s = "[";
    size_t i = 0;
    for (const py::handle& e : v) {
      s += (i ? ", " : "") + toml_value(e, key + "." + std::to_string(i));
      ++i;
    }
    return s + "]";
  }
  if (py::isinstance<py::dict>(v)) {
    std::string s = "{";
    size_t i = 0;
    for (const auto& [k, e] : v.cast<py::dict>()) {
      const std::string name = key_of(k, key);
      s += (i++ ? ", " : "") + toml_key(name) + " = " + toml_value(e, key + "." + name);
    }
    return s + "}";
  }
  fail_input(key + ": expected a number, boolean, string, list or dict, got " + quote_input(type_name(v)));
}

std::string toml_document(const py::dict& dict, const std::string& what) {
  std::string text;
  for (const auto& [k, v] : dict) {
    const std::string name = key_of(k, what);
    text += toml_key(name) + " = " + toml_value(v, what + ": " + name) + "\n";
  }
  return text;
}

std::vector<std::string> overrides(const py::object& given, const std::string& what) {
  std::vector<std::string> out;
  if (given.is_none()) return out;
  if (py::isinstance<py::dict>(given)) {
    for (const auto& [k, v] : given.cast<py::dict>()) {
      const std::string key = key_of(k, what);
      out.push_back(key + "=" + toml_value(v, what + ": " + key));
    }
    return out;
  }
  if (py::isinstance<py::str>(given)) fail_input(what + ": expected a list of \"key=value\" strings or a dict, got a string");
  for (const py::handle& o : given) {
    if (!py::isinstance<py::str>(o)) fail_input(what + ": expected \"key=value\" strings, got " + quote_input(type_name(o)));
    out.push_back(o.cast<std::string>());
  }
  return out;
}

}  // namespace vpsim::python
