// HwConfig from TOML (a preset file plus key=value overrides), and back.
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <string_view>

#include "golden/input/input_file.h"
#include "golden/input/quote.h"
#include "golden/input/toml_reader.h"
#include "golden/input/toml_text.h"
#include "hwmodel/config_error.h"
#include "hwmodel/hw_config.h"
#include "hwmodel/machine.h"
#include "hwmodel/object_order/groups.h"
#include "hwmodel/preset_dir.h"

namespace vpsim::hw {
namespace {

const char* toml_type_name(const toml::node& n) {
  static constexpr const char* kind[] = {"nothing", "a table",   "an array", "a string",   "an integer",
                                         "a float",   "a boolean", "a date",  "a time", "a date-time"};
  return kind[static_cast<int>(n.type())];
}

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
            // Only an integer node is asked for its value: toml++ converts a
            // float to int64 unchecked (-7.9863e34: undefined behaviour,
            // found by fuzz_hw_config).
            const auto v = n.is_integer() ? n.value<int64_t>() : std::nullopt;
            if (!v) throw ConfigError(name, where + "expected an integer");
            if (*v < 0) throw ConfigError(name, where + "must not be negative, got " + std::to_string(*v));
            // Never wrapped into range: 2^32 + 4 is not 4.
            if (uint64_t(*v) > uint64_t(std::numeric_limits<T>::max()))
              throw ConfigError(name, where + std::to_string(*v) + " is too large (at most " +
                                          std::to_string(std::numeric_limits<T>::max()) + ")");
            field = T(*v);
          },
          [&field] { return std::to_string(field); }};
}

Key real(std::string name, double& field) {
  return {name,
          [&field, name](const toml::node& n, const std::string& where) {
            const auto v = n.is_floating_point() || n.is_integer() ? n.value<double>() : std::nullopt;
            if (!v || !std::isfinite(*v))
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

// A format's three keys: "formats.<q>.format", ".rounding", ".saturate".
void format_keys(const std::string& quantity, arith::NumberFormat& q, std::vector<Key>& out) {
  const std::string base = "formats." + quantity;
  out.push_back({base + ".format",
                 [&q, key = base + ".format"](const toml::node& n, const std::string& where) {
                   const std::string want = "binary32, uq<I>.<F>, sq<I>.<F> or unorm<B> (at most 24 bits)";
                   if (!n.is_string()) throw ConfigError(key, where + "expected a string: " + want);
                   const std::string name = *n.value<std::string>();
                   if (!arith::parse_number_format(name, q))
                     throw ConfigError(key, where + "'" + quote_input(name) + "' is not " + want);
                 },
                 [&q] { return toml_string(arith::format_name(q)); }});
  out.push_back({base + ".rounding",
                 [&q, key = base + ".rounding"](const toml::node& n, const std::string& where) {
                   const auto v = n.value<std::string>();
                   if (!n.is_string() || (*v != "nearest-even" && *v != "truncate"))
                     throw ConfigError(key, where + "expected \"nearest-even\" or \"truncate\"");
                   q.rounding = *v == "truncate" ? arith::Rounding::Truncate : arith::Rounding::NearestEven;
                 },
                 [&q] { return toml_string(q.rounding == arith::Rounding::Truncate ? "truncate" : "nearest-even"); }});
  out.push_back(boolean(base + ".saturate", q.saturate));
}

std::vector<Key> memory_and_chip_keys(HwConfig& c) {
  SdramConfig& m = c.memory;
  return {
      {"architecture",
       [&c](const toml::node& n, const std::string& where) {
         if (!n.is_string()) throw ConfigError("architecture", where + "expected a string: " + machine_list());
         c.architecture = *n.value<std::string>();
       },
       [&c] { return toml_string(c.architecture); }},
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
         const std::string name = *n.value<std::string>();
         try {
           m.layout = parse_layout(name);
         } catch (const ConfigError&) {
           throw ConfigError("memory.layout", where + "'" + quote_input(name) + "' is not one of linear, blocked, skewed");
         }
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

// Every key of a config, in the order hw_config_to_toml writes them.
std::vector<Key> keys_of(HwConfig& c) {
  std::vector<Key> keys = memory_and_chip_keys(c);
  arith::for_each_format(c.formats, [&](const char* name, arith::NumberFormat& q) { format_keys(name, q, keys); });
  return keys;
}

toml::table parse_text(const std::string& text, const std::string& origin) {
  try {
    return parse_toml_text(text, origin);
  } catch (const TomlSyntaxError& e) {
    throw ConfigError(origin, std::to_string(e.line) + ":" + std::to_string(e.column) + ": " + e.what);
  }
}

// One "key=value" override (golden/input/toml_reader.h) as a table holding just that key.
toml::table override_table(const std::string& text) {
  TomlOverride o;
  try {
    o = parse_override(text);
  } catch (const TomlOverrideError& e) {
    if (e.key.empty()) throw ConfigError(e.label, e.problem);
    throw ConfigError(e.key, e.what());
  }
  toml::table t;
  toml::table* at = &t;
  for (size_t i = 0; i + 1 < o.path.size(); ++i)
    at = at->insert_or_assign(o.path[i], toml::table{}).first->second.as_table();
  at->insert_or_assign(o.path.back(), o.value());
  return t;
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

namespace {

// What each quantity's format must hold whatever the frame: weights their
// fraction, gradients a sign, colours, opacities and pixels 1.0.
void check_format_ranges(const arith::Formats& formats) {
  arith::for_each_format(formats, [](const std::string& name, const arith::NumberFormat& q) {
    const std::string key = "formats." + name + ".format", text = arith::format_name(q);
    if (q.binary32()) return;
    if (name == "weight") {
      if (q.kind == arith::NumberFormat::Kind::Fixed && q.frac_bits < 1)
        throw ConfigError(key, text + " has no fraction bits: every interpolation weight would be 0");
    } else if (name == "gradient") {
      if (!(q.kind == arith::NumberFormat::Kind::Fixed && q.is_signed))
        throw ConfigError(key, text + " cannot hold negative gradient components: use a signed sq<I>.<F>");
    } else if (name != "sample" && q.max_value() < 1.0) {
      throw ConfigError(key, text + " cannot hold 1.0 (at most " + number_text(q.max_value()) +
                                 "): colours, opacities and pixels reach it; use uq1.<F> or unorm<B>");
    }
  });
}

}  // namespace

void HwConfig::validate() const {
  check_format_ranges(formats);
  if (!find_machine(architecture))
    throw ConfigError("architecture", "'" + quote_input(architecture) + "' is not a machine: " + machine_list());
  if (pipelines < 1 || pipelines > kMaxLanes || (pipelines & (pipelines - 1)) != 0)
    throw ConfigError("pipelines", "must be 1, 2, 4, 8 or 16, got " + std::to_string(pipelines));
  if (slice_slots != 0 && slice_slots < 4)
    throw ConfigError("slice_slots", "a plane reads four slices (t-1 .. t+2): need >= 4, got " +
                                         std::to_string(slice_slots));
  if (section_width < 0 || section_width > 1 << 16)
    throw ConfigError("section_width", "must be 0 (no sectioning) or 1 .. 65536 columns, got " +
                                           std::to_string(section_width));
  if (section_memory_bits < 1 || section_memory_bits > 4096)
    throw ConfigError("section_memory_bits", "must be 1 .. 4096 bits per cycle, got " +
                                                 std::to_string(section_memory_bits));
  if (link_fifo_depth < 2)
    throw ConfigError("link_fifo_depth", "one group per cycle needs >= 2, got " + std::to_string(link_fifo_depth));
  if (link_fifo_depth > 4096)  // each link allocates its depth in groups
    throw ConfigError("link_fifo_depth", "must be at most 4096, got " + std::to_string(link_fifo_depth));
  for (auto [key, v] : {std::pair{"interpolation_latency", interpolation_latency},
                        std::pair{"gradient_latency", gradient_latency}, std::pair{"shading_latency", shading_latency},
                        std::pair{"compositing_latency", compositing_latency}})
    if (v < 1 || v > 64) throw ConfigError(key, "must be in 1..64 cycles, got " + std::to_string(v));
  if (!(stall_rate >= 0 && stall_rate < 1)) throw ConfigError("stall_rate", "must be in [0, 1)");
  memory.validate();
  // A watchdog shorter than a legitimate wait stopped valid runs with an
  // internal error (found writing fuzz_hw_config: a 7.9 MHz memory, or
  // stall_rate 0.99, with watchdog_cycles 100).
  const uint64_t need = min_watchdog_cycles();
  if (watchdog_cycles < need)
    throw ConfigError("watchdog_cycles", "must be >= " + std::to_string(need) +
                                             " for these memory timings, clocks and stall_rate (the longest wait "
                                             "they allow without progress), got " + std::to_string(watchdog_cycles));
}

uint64_t HwConfig::min_watchdog_cycles() const {
  const SdramConfig& m = memory;
  uint64_t wait = 1;  // ideal memory: the next cycle
  if (!m.ideal) {
    // Memory cycles, from a request reaching the head of its queue to its
    // last beat: a refresh falling due (every open bank to close: tRAS or
    // the last burst, one PRECHARGE a cycle; tRC; REFRESH; tRFC), twice in
    // a row (a refresh can run late into the next interval), then a row
    // conflict (PRECHARGE after tRAS, tRP, ACTIVATE after tRC and tRRD,
    // tRCD), the READ after tCCD or the data bus, tCL and the burst.
    const uint64_t beats = m.beat_cycles();
    const uint64_t refresh = m.t_refi ? uint64_t(m.t_ras) + beats + m.banks + m.t_rc + m.t_rfc : 0;
    const uint64_t read = uint64_t(m.t_ras) + m.t_rp + m.t_rc + m.t_rrd + m.t_rcd + std::max<uint64_t>(m.t_ccd, beats) +
                          m.t_cl + beats;
    const uint64_t mem = 2 * refresh + read;
    // In pipeline cycles (rounded up), and two for the crossing and the delivery.
    wait = (mem * m.pipe_ratio() + m.mem_ratio() - 1) / m.mem_ratio() + 2;
  }
  // A ray state through the section memory (160 bits at section_memory_bits a
  // cycle): the compositor's mover makes progress once per state.
  wait = std::max<uint64_t>(wait, (160 + uint64_t(std::max(section_memory_bits, 1)) - 1) /
                                      uint64_t(std::max(section_memory_bits, 1)) + 2);
  // No unit moving for n cycles at stall rate r has probability r^n, below
  // e^-50 for n = 50 / (1 - r).
  const double stalls = stall_rate > 0 ? std::ceil(50.0 / (1.0 - stall_rate)) : 0.0;
  const uint64_t stall_cycles = stalls < 1e15 ? uint64_t(stalls) : uint64_t(1e15);
  return std::max<uint64_t>(100, wait + stall_cycles);
}

HwConfig parse_hw_config(const std::string& text, const std::string& origin,
                         const std::vector<std::string>& overrides) {
  HwConfig c;
  auto keys = keys_of(c);
  auto apply = [&](const toml::table& t, const std::string& where) {
    std::vector<std::pair<std::string, const toml::node*>> all;
    leaves(t, "", all);
    for (const auto& [name, node] : all) {
      auto k = std::find_if(keys.begin(), keys.end(), [&n = name](const Key& x) { return x.name == n; });
      if (k == keys.end()) {
        // "memory = 5": a table's name given a value.
        const bool is_table = std::any_of(keys.begin(), keys.end(), [&n = name](const Key& x) { return x.name.rfind(n + ".", 0) == 0; });
        if (is_table) throw ConfigError(name, where + "expected a table ([" + name + "] or " + name + ".KEY = ...), got " + std::string(toml_type_name(*node)));
        std::vector<std::string> known;
        for (const Key& x : keys) known.push_back(x.name);
        const std::string near = closest_key(name, known);
        throw ConfigError(name, where + "unknown key" + (near.empty() ? "" : "; did you mean " + near + "?") +
                                    " (docs/hwmodel.md lists the keys)");
      }
      k->read(*node, where);
    }
  };
  apply(parse_text(text, origin), quote_input(origin) + ": ");
  for (const std::string& o : overrides) apply(override_table(o), override_label(o) + ": ");
  c.validate();
  return c;
}

HwConfig load_hw_config(const std::string& preset_or_file, const std::vector<std::string>& overrides) {
  std::string path = preset_or_file;
  if (path.find('/') == std::string::npos && path.find(".toml") == std::string::npos)
    path = preset_dir() + "/" + path + ".toml";
  std::string text;
  try {
    text = read_input_file(path, path, kMaxTextFileBytes, "hardware configs");
  } catch (const InputError& e) {
    throw ConfigError("--hw", std::string(e.what()) + " (a preset name from hwmodel/presets/ or a TOML file)");
  }
  return parse_hw_config(text, path, overrides);
}

std::string hw_config_to_toml(const HwConfig& config) {
  HwConfig c = config;
  std::string out = "# vpsim hardware configuration, resolved: every key with the value used\n";
  std::string table;  // the keys' table: all before the last dot ("formats.sample")
  for (const Key& k : keys_of(c)) {
    const size_t dot = k.name.rfind('.');
    const std::string t = dot == std::string::npos ? "" : k.name.substr(0, dot);
    if (t != table) {
      out += "\n[" + t + "]\n";
      table = t;
    }
    out += k.name.substr(dot == std::string::npos ? 0 : dot + 1) + " = " + k.print() + "\n";
  }
  return out;
}

}  // namespace vpsim::hw
