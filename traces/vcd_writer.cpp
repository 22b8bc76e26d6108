#include "traces/vcd_writer.h"

#include <fnmatch.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <ostream>

#include "golden/input/errors.h"
#include "traces/trace_text.h"

namespace vpsim {
namespace {

// VCD identifiers: printable ASCII '!' .. '~' but '$' (which starts keywords:
// some readers trip on it), base 93, shortest first.
std::string identifier(size_t n) {
  std::string id;
  do {
    const char c = char('!' + n % 93);
    id += c < '$' ? c : char(c + 1);
    n /= 93;
  } while (n > 0);
  return id;
}

// The scopes of the selected signals as a tree, in order of first appearance.
struct Scope {
  std::string name;
  std::vector<std::pair<std::string, size_t>> vars;  // leaf name, selection index
  std::vector<std::unique_ptr<Scope>> children;
  Scope& child(const std::string& n) {
    for (auto& c : children)
      if (c->name == n) return *c;
    children.push_back(std::make_unique<Scope>());
    children.back()->name = n;
    return *children.back();
  }
};

void write_scope(std::string& out, const Scope& s, const sim::ProbeSampler& sampler, const std::vector<std::string>& ids) {
  for (const auto& [leaf, k] : s.vars) {
    const sim::Probe& p = sampler.probe(k);
    out += "$var " + std::string(p.is_signed ? "integer " : "wire ") + std::to_string(p.width) + " " + ids[k] + " " +
           leaf + " $end\n";
  }
  for (const auto& c : s.children) {
    out += "$scope module " + c->name + " $end\n";
    write_scope(out, *c, sampler, ids);
    out += "$upscope $end\n";
  }
}

std::string mb(uint64_t bytes) { return human_bytes(double(bytes)); }

}  // namespace

std::vector<size_t> select_signals(const sim::ProbeSet& probes, const std::string& patterns, const std::string& flag) {
  std::vector<std::string> list;
  for (size_t a = 0; a <= patterns.size();) {
    const size_t b = std::min(patterns.find(',', a), patterns.size());
    const std::string p = patterns.substr(a, b - a);
    if (p.empty()) fail_input(flag + " '" + patterns + "': empty pattern (patterns are separated by commas)");
    list.push_back(p);
    a = b + 1;
  }
  std::vector<bool> chosen(probes.size(), false);
  for (const std::string& p : list) {
    bool any = false;
    for (size_t i = 0; i < probes.size(); ++i)
      if (fnmatch(p.c_str(), probes.probes()[i].name.c_str(), 0) == 0) chosen[i] = any = true;
    if (!any)
      fail_input(flag + " '" + patterns + "': pattern '" + p + "' matches none of the " +
                 std::to_string(probes.size()) + " signals (e.g. " + probes.probes().front().name + ", " +
                 probes.probes()[probes.size() / 2].name + "; docs/traces.md lists them)");
  }
  std::vector<size_t> out;
  for (size_t i = 0; i < probes.size(); ++i)
    if (chosen[i]) out.push_back(i);
  return out;
}

std::vector<VcdViewGroup> vcd_view_groups() {
  std::vector<VcdViewGroup> g;
  g.push_back({"cycle", {"chip.cycle"}});
  g.push_back(
      {"sequencer: plane, beam, group issued",
       {"interp.sequencer.busy", "interp.sequencer.starved", "interp.sequencer.blocked", "interp.sequencer.plane",
        "interp.sequencer.slice", "interp.sequencer.beam", "interp.sequencer.group"}});
  for (const char* u : {"interp.lerp_i", "interp.lerp_jk", "gradient", "shading", "compositing"}) {
    const std::string n = u;
    g.push_back(
        {n + ": busy / starved / blocked / stalled", {n + ".busy", n + ".starved", n + ".blocked", n + ".stalled"}});
  }
  g.push_back({"links: entries held",
               {"link.columns.count", "link.lerped_i.count", "interp.beam_fifo.count", "link.samples.count",
                "gradient.beam_fifo1.count", "link.gradients.count", "link.shaded.count"}});
  g.push_back({"lane 0: columns in flight",
               {"pipe0.columns.column", "pipe0.samples.column", "pipe0.shaded.column", "pipe0.shaded.valid"}});
  g.push_back({"slice memories and loader",
               {"loader.slots_used", "loader.slices_complete", "loader.bursts_requested", "loader.write_buffer",
                "slices.bank0.reads", "slices.bank0.writes"}});
  g.push_back({"voxel memory module 0",
               {"voxmem.responses.count", "voxmem.m0.requests.count", "voxmem.m0.queued", "voxmem.m0.in_flight",
                "voxmem.m0.activates", "voxmem.m0.reads", "voxmem.m0.precharges", "voxmem.m0.refreshes",
                "voxmem.m0.bank0.row", "voxmem.m0.bank1.row", "voxmem.m0.bank2.row", "voxmem.m0.bank3.row"}});
  return g;
}

std::string vcd_save_file_path(const std::string& vcd) {
  const std::filesystem::path p(vcd);
  return (p.extension() == ".vcd" ? std::filesystem::path(p).replace_extension(".gtkw") : std::filesystem::path(vcd + ".gtkw"))
      .string();
}

VcdWriter::VcdWriter(VcdOptions options)
    : options_(std::move(options)), stream_(options_.path), save_(vcd_save_file_path(options_.path)) {}

// The signals shown when the save file opens, under headings; those not
// selected are left out, every other one is a click away in GTKWave's tree.
void VcdWriter::write_save_file() {
  std::map<std::string, size_t> by_name;
  for (size_t k = 0; k < sampler_->size(); ++k) by_name[sampler_->probe(k).name] = k;
  const double period = double(time_num_) / double(time_den_);  // time units per cycle
  const uint64_t shown = std::min<uint64_t>(options_.end - options_.begin, 400);  // about six beams at 256^3
  std::string t = "[*] GTKWave save file written by vpsim with " + options_.path +
                  ": gtkwave <that file> <this file>\n[dumpfile] \"" +
                  std::filesystem::absolute(options_.path).string() + "\"\n[timestart] 0\n[size] 1400 900\n[pos] -1 -1\n";
  char zoom[64];  // GTKWave's zoom: about 4 * 2^-z time units across this window
  std::snprintf(zoom, sizeof zoom, "*%.6f", -std::log2(double(shown) * period / 4.0));
  t += std::string(zoom) + " -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1 -1\n";
  t += "[sst_width] 260\n[signals_width] 300\n[sst_expanded] 1\n[sst_vpaned_height] 300\n";
  const auto group = [&](const std::string& heading, const std::vector<std::string>& names) {
    std::string body;
    for (const std::string& n : names) {
      const auto it = by_name.find(n);
      if (it == by_name.end()) continue;
      const sim::Probe& p = sampler_->probe(it->second);
      // flags: 28 binary, 24 decimal, 420 signed decimal; GTKWave names wire vectors with their range
      if (p.is_signed) body += "@420\n" + n + "\n";
      else if (p.width == 1) body += "@28\n" + n + "\n";
      else body += "@24\n" + n + "[" + std::to_string(p.width - 1) + ":0]\n";
    }
    if (!body.empty()) t += "@200\n-" + heading + "\n" + body;
  };
  for (const VcdViewGroup& g : vcd_view_groups()) group(g.heading, g.signals);
  save_.write(t);
}

void VcdWriter::attach(const sim::ProbeSet& probes, double clock_mhz, uint64_t estimated_cycles, std::ostream& notes) {
  sampler_.emplace(probes, select_signals(probes, options_.signals, "--trace-signals"));
  const size_t n = sampler_->size();
  ids_.resize(n);
  for (size_t k = 0; k < n; ++k) ids_[k] = identifier(k);
  last_.assign(n, 0);

  // Time units per cycle: whole ns if the period is, else ps (rounded per cycle, never accumulated).
  const double period_ps = 1e6 / clock_mhz;
  const bool whole_ns = std::abs(period_ps / 1000 - std::round(period_ps / 1000)) < 1e-9 && period_ps >= 1000;
  const char* unit = whole_ns ? "1 ns" : "1 ps";
  if (whole_ns) {
    time_num_ = uint64_t(std::llround(period_ps / 1000));
    time_den_ = 1;
  } else {  // 1 ps resolution: k ps per cycle as a fraction with denominator 1000
    time_num_ = uint64_t(std::llround(period_ps * 1000));
    time_den_ = 1000;
  }

  std::string h;
  h += "$date\n  (not recorded: identical runs give identical traces)\n$end\n";
  h += "$version\n  vpsim " + std::string(trace_version()) + "\n$end\n";
  std::string c = options_.comment + "\nwindow: cycles " + std::to_string(options_.begin) + " .. " +
                  (options_.end == UINT64_MAX ? std::string("end of run") : std::to_string(options_.end - 1)) +
                  "; time 0 = cycle " + std::to_string(options_.begin) + "; one cycle = " +
                  trace_number(period_ps / 1000, 6) + " ns (" + trace_number(clock_mhz, 6) +
                  " MHz); values at time t are those at the end of that cycle\n";
  for (char& ch : c)
    if (ch == '$') ch = '%';  // "$end" inside the text would end the comment
  h += "$comment\n" + c + "$end\n";
  h += std::string("$timescale ") + unit + " $end\n";
  Scope root;
  for (size_t k = 0; k < n; ++k) {
    const std::string& name = sampler_->probe(k).name;
    Scope* s = &root;
    size_t a = 0;
    for (size_t dot; (dot = name.find('.', a)) != std::string::npos; a = dot + 1) s = &s->child(name.substr(a, dot - a));
    s->vars.push_back({name.substr(a), k});
  }
  write_scope(h, root, *sampler_, ids_);
  h += "$enddefinitions $end\n";
  stream_.write(h);

  // The bound: every signal changing in every cycle, and a time stamp per cycle;
  // the estimate: each at its expected rate (but a time stamp in every cycle).
  uint64_t per_cycle = 0, dump = 0;
  double rated = 0;
  for (size_t k = 0; k < n; ++k) {
    const sim::Probe& p = sampler_->probe(k);
    const uint64_t b = (p.width == 1 ? 1 : p.width + 2) + ids_[k].size() + 1;
    per_cycle += b;
    dump += b;
    rated += std::min(1.0, p.rate) * double(b);
  }
  const uint64_t stamp = 2 + std::to_string((estimated_cycles * 4 + 1000000) * time_num_ / time_den_).size();
  per_cycle_bytes_ = per_cycle + stamp;
  expected_per_cycle_ = rated + double(stamp);
  header_bytes_ = h.size() + dump + 32;

  const bool open_end = options_.end == UINT64_MAX;
  const uint64_t window = open_end ? (estimated_cycles > options_.begin ? estimated_cycles - options_.begin : 0)
                                   : options_.end - options_.begin;
  notes << "trace: vcd: " << n << " of " << probes.size() << " signals, "
        << (open_end ? "cycles " + std::to_string(options_.begin) + " to the end (~" + cycles_text(window) + ")"
                     : "cycles " + std::to_string(options_.begin) + " .. " + std::to_string(options_.end - 1))
        << ": ~" << mb(expected(window)) << " expected, " << mb(bound(window))
        << " at most (every signal changing every cycle); a whole frame (~" << cycles_text(estimated_cycles)
        << "): ~" << mb(expected(estimated_cycles)) << " expected, " << mb(bound(estimated_cycles)) << " at most\n";
  if (expected(window) > options_.max_bytes)
    fail_input("--trace-vcd " + options_.path + ": ~" + mb(expected(window)) + " expected for " +
               cycles_text(window) + " of " + std::to_string(n) + " signals exceeds --trace-max-mb " +
               std::to_string(options_.max_bytes / 1000000) +
               ": choose cycles with --trace-window A:B, fewer signals with --trace-signals, or raise --trace-max-mb");
  write_save_file();
  if (options_.begin == 0) sampler_->start();
}

void VcdWriter::write_time(uint64_t now) {
  const uint64_t t = ((now - options_.begin) * time_num_ + time_den_ / 2) / time_den_;
  line_ += '#';
  line_ += std::to_string(t);
  line_ += '\n';
}

void VcdWriter::write_value(size_t k, uint64_t v) {
  const unsigned w = sampler_->probe(k).width;
  if (w == 1) {
    line_ += char('0' + (v & 1));
  } else {
    line_ += 'b';
    if (v == 0) line_ += '0';
    for (int b = 63 - __builtin_clzll(v | 1); v && b >= 0; --b) line_ += char('0' + ((v >> b) & 1));
    line_ += ' ';
  }
  line_ += ids_[k];
  line_ += '\n';
}

void VcdWriter::dump(uint64_t now) {
  const std::vector<uint64_t>& v = sampler_->sample();
  line_.clear();
  if (!dumped_) {
    write_time(now);
    line_ += "$dumpvars\n";
    for (size_t k = 0; k < v.size(); ++k) write_value(k, v[k]);
    line_ += "$end\n";
    dumped_ = true;
  } else {
    bool stamped = false;
    for (size_t k = 0; k < v.size(); ++k) {
      if (v[k] == last_[k]) continue;
      if (!stamped) write_time(now), stamped = true;
      write_value(k, v[k]);
    }
  }
  last_ = v;
  if (line_.empty()) return;
  stream_.write(line_);
  if (stream_.bytes() > options_.max_bytes)
    fail_input("--trace-vcd " + options_.path + ": the trace passed --trace-max-mb " +
               std::to_string(options_.max_bytes / 1000000) + " at cycle " + std::to_string(now) +
               ": choose cycles with --trace-window A:B, fewer signals with --trace-signals, or raise --trace-max-mb");
}

void VcdWriter::finish(uint64_t cycles) {
  if (!dumped_)
    fail_input("--trace-window: the run took " + std::to_string(cycles) + " cycles and ended before cycle " +
               std::to_string(options_.begin) + ", where the VCD window starts");
  line_.clear();
  write_time(std::min(cycles, options_.end));  // the window's end: the last values get their duration
  stream_.write(line_);
}

}  // namespace vpsim
