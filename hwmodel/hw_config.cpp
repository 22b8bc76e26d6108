// HwConfig from TOML (a preset file plus key=value overrides), and back.
#include <toml++/toml.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

#include "hwmodel/config_error.h"
#include "hwmodel/hw_config.h"

namespace vpsim::hw {
namespace {

// One key of the config: how to read it from TOML and how to print it.
struct Key {
  std::string name;
  std::function<void(const toml::node&, const std::string& where)> read;
  std::function<std::string()> print;
};

template <class T>
Key integer(std::string name, T& field) {
  return {name,
          [&field, name](const toml::node& n, const std::string& where) {
            const auto v = n.value<int64_t>();
            if (!n.is_integer() || !v) throw ConfigError(name, where + "expected an integer");
            if (*v < 0) throw ConfigError(name, where + "must not be negative, got " + std::to_string(*v));
            field = T(*v);
          },
          [&field] { return std::to_string(field); }};
}

Key real(std::string name, double& field) {
  return {name,
          [&field, name](const toml::node& n, const std::string& where) {
            const auto v = n.value<double>();
            if (!(n.is_floating_point() || n.is_integer()) || !v || !std::isfinite(*v))
              throw ConfigError(name, where + "expected a finite number");
            field = *v;
          },
          [&field] {
            std::ostringstream s;
            s.precision(17);
            s << field;
            std::string t = s.str();
            if (t.find_first_of(".e") == std::string::npos) t += ".0";
            return t;
          }};
}

Key boolean(std::string name, bool& field) {
  return {name,
          [&field, name](const toml::node& n, const std::string& where) {
            if (!n.is_boolean()) throw ConfigError(name, where + "expected true or false");
            field = *n.value<bool>();
          },
          [&field] { return std::string(field ? "true" : "false"); }};
}

std::vector<Key> keys_of(HwConfig& c) {
  SdramConfig& m = c.memory;
  return {
      integer("pipelines", c.pipelines),
      integer("slice_slots", c.slice_slots),
      integer("section_width", c.section_width),
      integer("section_memory_bits", c.section_memory_bits),
      integer("section_memory_states", c.section_memory_states),
      integer("link_fifo_depth", c.link_fifo_depth),
      integer("interpolation_latency", c.interpolation_latency),
      integer("gradient_latency", c.gradient_latency),
      integer("shading_latency", c.shading_latency),
      integer("compositing_latency", c.compositing_latency),
      integer("watchdog_cycles", c.watchdog_cycles),
      real("stall_rate", c.stall_rate),
      integer("seed", c.seed),
      {"memory.layout",
       [&m](const toml::node& n, const std::string& where) {
         if (!n.is_string()) throw ConfigError("memory.layout", where + "expected \"linear\", \"blocked\" or \"skewed\"");
         m.layout = parse_layout(*n.value<std::string>());
       },
       [&m] {
         std::string s = "\"";
         s.append(layout_name(m.layout)).push_back('"');
         return s;
       }},
      integer("memory.modules", m.modules),
      integer("memory.banks", m.banks),
      integer("memory.row_bytes", m.row_bytes),
      integer("memory.bus_bits", m.bus_bits),
      integer("memory.burst_length", m.burst_length),
      integer("memory.word_bits", m.word_bits),
      integer("memory.module_mbytes", m.module_mbytes),
      boolean("memory.ddr", m.ddr),
      integer("memory.t_rcd", m.t_rcd),
      integer("memory.t_cl", m.t_cl),
      integer("memory.t_rp", m.t_rp),
      integer("memory.t_ras", m.t_ras),
      integer("memory.t_rc", m.t_rc),
      integer("memory.t_rrd", m.t_rrd),
      integer("memory.t_ccd", m.t_ccd),
      integer("memory.t_rfc", m.t_rfc),
      integer("memory.t_refi", m.t_refi),
      real("memory.mem_clock_mhz", m.mem_clock_mhz),
      real("memory.pipeline_clock_mhz", m.pipeline_clock_mhz),
      integer("memory.request_fifo_depth", m.request_fifo_depth),
      integer("memory.queue_depth", m.queue_depth),
      integer("memory.return_depth", m.return_depth),
      integer("memory.response_fifo_depth", m.response_fifo_depth),
      boolean("memory.ideal", m.ideal),
  };
}

toml::table parse_text(const std::string& text, const std::string& origin) {
  try {
    return toml::parse(text, std::string_view(origin));
  } catch (const toml::parse_error& e) {
    throw ConfigError(origin, std::to_string(e.source().begin.line) + ":" + std::to_string(e.source().begin.column) +
                                  ": " + std::string(e.description()));
  }
}

// Every leaf of the table as a dotted key.
void leaves(const toml::table& t, const std::string& prefix, std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix + std::string(k.str());
    if (const toml::table* sub = v.as_table())
      leaves(*sub, key + ".", out);
    else
      out.emplace_back(key, &v);
  }
}

}  // namespace

HwConfig parse_hw_config(const std::string& text, const std::string& origin,
                         const std::vector<std::string>& overrides) {
  HwConfig c;
  auto keys = keys_of(c);
  auto apply = [&](const toml::table& t, const std::string& where) {
    std::vector<std::pair<std::string, const toml::node*>> all;
    leaves(t, "", all);
    for (const auto& [name, node] : all) {
      auto k = std::find_if(keys.begin(), keys.end(), [&n = name](const Key& x) { return x.name == n; });
      if (k == keys.end()) throw ConfigError(name, where + "unknown key (docs/hwmodel.md lists the keys)");
      k->read(*node, where);
    }
  };
  apply(parse_text(text, origin), origin + ": ");
  for (const std::string& o : overrides) {
    const size_t eq = o.find('=');
    if (eq == std::string::npos || eq == 0) throw ConfigError(o, "expected key=value");
    const std::string key = o.substr(0, eq), value = o.substr(eq + 1);
    // The value as TOML if it parses as one, else as a string.
    toml::table t;
    try {
      t = toml::parse(key + " = " + value);
    } catch (const toml::parse_error&) {
      t = toml::parse(key + " = \"\"\"" + value + "\"\"\"");
    }
    apply(t, "override \"" + o + "\": ");
  }
  c.validate();
  return c;
}

HwConfig load_hw_config(const std::string& preset_or_file, const std::vector<std::string>& overrides) {
  std::string path = preset_or_file;
  if (path.find('/') == std::string::npos && path.find(".toml") == std::string::npos)
    path = std::string(VPSIM_PRESET_DIR) + "/" + path + ".toml";
  std::ifstream in(path);
  if (!in) throw ConfigError("--hw", "cannot read " + path + " (a preset name from hwmodel/presets/ or a TOML file)");
  std::ostringstream s;
  s << in.rdbuf();
  return parse_hw_config(s.str(), path, overrides);
}

std::string hw_config_to_toml(const HwConfig& config) {
  HwConfig c = config;
  std::string out = "# vpsim hardware configuration, resolved: every key with the value used\n";
  bool in_memory = false;
  for (const Key& k : keys_of(c)) {
    const bool mem = k.name.rfind("memory.", 0) == 0;
    if (mem && !in_memory) {
      out += "\n[memory]\n";
      in_memory = true;
    }
    out += (mem ? k.name.substr(7) : k.name) + " = " + k.print() + "\n";
  }
  return out;
}

}  // namespace vpsim::hw
