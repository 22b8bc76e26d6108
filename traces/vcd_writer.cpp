#include "traces/vcd_writer.h"

#include <fnmatch.h>

#include <cmath>
#include <map>
#include <ostream>

#include "golden/errors.h"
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

VcdWriter::VcdWriter(VcdOptions options) : options_(std::move(options)), stream_(options_.path) {}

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
