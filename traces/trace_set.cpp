#include "traces/trace_set.h"

#include <charconv>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <ostream>
#include <utility>

#include "golden/input/errors.h"
#include "traces/slice_csv.h"
#include "traces/timeline_writer.h"
#include "traces/trace_text.h"
#include "traces/vcd_writer.h"

namespace vpsim {
namespace {

bool parse_cycle(const std::string& s, uint64_t& v) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return !s.empty() && ec == std::errc() && end == s.data() + s.size();
}

// The run in words, for the VCD's $comment and the CSV's header.
std::string run_comment(const TraceOptions& o) {
  return "command: " + o.command + "\nresolved config: " + o.hw_path + " (hardware), " + o.scene_path + " (scene)";
}

// The file a name stands for when it is renamed into place: the directory
// resolved (links, "..") and the last name as it is, since rename replaces
// a link rather than what it points to.
std::filesystem::path file_identity(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p = fs::absolute(path, ec).lexically_normal();
  const fs::path parent = fs::weakly_canonical(p.parent_path(), ec);
  return (ec ? p.parent_path() : parent) / p.filename();
}

void check_limits(const TraceOptions& o) {
  if (o.max_mb == 0 || o.max_mb > (uint64_t(1) << 40))
    fail_input("--trace-max-mb " + std::to_string(o.max_mb) + ": must be 1 .. 2^40");
  if (o.min_stall == 0) fail_input("--trace-min-stall 0: must be >= 1 cycle");
}

}  // namespace

void check_trace_options(const TraceOptions& o, const std::vector<std::string>& outputs) {
  if (!o.window.empty()) parse_window(o.window);
  check_limits(o);
  std::vector<std::pair<std::string, std::string>> files;  // what, path
  for (const std::string& p : outputs) files.emplace_back("the run's output", p);
  if (!o.vcd.empty()) {
    files.emplace_back("--trace-vcd", o.vcd);
    files.emplace_back("the GTKWave file of --trace-vcd", vcd_save_file_path(o.vcd));
  }
  if (!o.timeline.empty()) files.emplace_back("--trace-timeline", o.timeline);
  if (!o.csv.empty()) files.emplace_back("--trace-csv", o.csv);
  for (size_t j = outputs.size(); j < files.size(); ++j)
    for (size_t i = 0; i < j; ++i)
      if (file_identity(files[i].second) == file_identity(files[j].second))
        fail_input(files[j].first + " " + files[j].second + " is the same file as " + files[i].first + " " +
                   files[i].second + ": give each trace a name of its own");
}

CycleWindow parse_window(const std::string& text) {
  CycleWindow w;
  const size_t colon = text.find(':');
  const auto bad = [&](const std::string& why) {
    fail_input("--trace-window '" + text + "': " + why + " (expected A:B in cycles, B exclusive; A: or :B for open ends)");
  };
  if (colon == std::string::npos) bad("no ':'");
  const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
  if (!a.empty() && !parse_cycle(a, w.begin)) bad("'" + a + "' is not a cycle number");
  if (!b.empty() && !parse_cycle(b, w.end)) bad("'" + b + "' is not a cycle number");
  if (a.empty() && b.empty()) bad("both ends missing");
  if (w.end <= w.begin) bad("the window is empty");
  return w;
}

TraceSet::TraceSet(const TraceOptions& options, std::ostream& notes) : options_(options), notes_(notes) {
  if (!options_.window.empty()) window_ = parse_window(options_.window);
  check_limits(options_);
  if (!options_.vcd.empty()) {
    VcdOptions v;
    v.path = options_.vcd;
    v.signals = options_.signals;
    v.begin = window_.begin;
    v.end = window_.end;
    v.max_bytes = options_.max_mb * 1000000;
    v.comment = run_comment(options_) + "\nhw.toml:\n" + options_.hw_toml;
    vcd_ = std::make_unique<VcdWriter>(v);
  }
  if (!options_.timeline.empty()) {
    TimelineOptions t;
    t.path = options_.timeline;
    t.begin = window_.begin;
    t.end = window_.end;
    t.counter_period = options_.counter_period;
    t.min_stall = options_.min_stall;
    t.metadata_json = nlohmann::json{{"vpsim_version", trace_version()},
                                     {"command", options_.command},
                                     {"config", {{"hardware", options_.hw_path}, {"scene", options_.scene_path}}},
                                     {"hw_toml", options_.hw_toml},
                                     {"scene_toml", options_.scene_toml}}
                          .dump();
    timeline_ = std::make_unique<TimelineWriter>(t);
  }
  if (!options_.csv.empty()) csv_ = std::make_unique<SliceCsvWriter>(options_.csv, run_comment(options_));
}

TraceSet::~TraceSet() = default;

void TraceSet::attach(const hw::ChipProbes& probes) {
  if (vcd_) vcd_->attach(probes.signals, probes.clock_mhz, probes.estimated_cycles, notes_);
  if (timeline_) timeline_->attach(probes);
  if (csv_) csv_->attach(probes);
}

void TraceSet::cycle(uint64_t now) {
  if (vcd_) vcd_->cycle(now);
  if (timeline_) timeline_->cycle(now);
  if (csv_) csv_->cycle(now);
}

void TraceSet::finish(uint64_t cycles) {
  if (window_.begin >= cycles && (vcd_ || timeline_))
    fail_input("--trace-window " + options_.window + ": the run took " + std::to_string(cycles) +
               " cycles and ended before the window");
  if (vcd_) vcd_->finish(cycles);
  if (timeline_) timeline_->finish(cycles);
  if (csv_) csv_->finish(cycles);
}

void TraceSet::commit(FileSet& files) {
  auto done = [&](AtomicStream& s, const std::string& what) {
    files.add(s.path());
    s.commit();
    notes_ << "trace: " << what << ": " << s.path() << ", " << human_bytes(double(s.bytes())) << "\n";
  };
  if (vcd_) {
    done(vcd_->stream(), "vcd");
    done(vcd_->save_file(), "vcd view for GTKWave");
  }
  if (timeline_)
    done(timeline_->stream(), "timeline (" + std::to_string(timeline_->events()) + " events, counters every " +
                                  std::to_string(timeline_->counter_period()) + " cycles)");
  if (csv_) done(csv_->stream(), "csv (" + std::to_string(csv_->rows()) + " rows)");
}

}  // namespace vpsim
