#include "traces/timeline_writer.h"

#include <nlohmann/json.hpp>

#include "traces/trace_text.h"

namespace vpsim {
namespace {

constexpr int kUnitsPid = 1, kCountersPid = 2, kSectionsTid = 1000;
const char* const kStateName[] = {"idle", "busy", "starved", "blocked", "stalled"};
// The counters of ChipProbes the memory tracks need, by their stat names
// "voxmem.<leaf>": bytes first (the bandwidth), then the commands' (the series
// of the counter named "voxmem").
const char* const kMemory = "voxmem";
const char* const kMemoryLeaves[] = {"bytes", "row_hits", "row_misses", "activates", "precharges", "refreshes"};

std::string quoted(const std::string& s) { return nlohmann::json(s).dump(); }

}  // namespace

TimelineWriter::TimelineWriter(TimelineOptions options) : options_(std::move(options)), stream_(options_.path) {}

void TimelineWriter::begin_event() {
  buf_.clear();
  if (events_++) buf_ += ",\n";
}

void TimelineWriter::span(const char* cat, int pid, int tid, const std::string& name, uint64_t c0, uint64_t c1,
                          const std::string& args) {
  begin_event();
  buf_ += "{\"ph\":\"X\",\"cat\":\"" + std::string(cat) + "\",\"pid\":" + std::to_string(pid) +
          ",\"tid\":" + std::to_string(tid) + ",\"name\":" + quoted(name) + ",\"ts\":";
  append_us(buf_, ts_us(c0));
  buf_ += ",\"dur\":";
  append_us(buf_, double(c1 - c0) * us_per_cycle_);
  buf_ += ",\"args\":{\"cycle\":" + std::to_string(c0) + ",\"cycles\":" + std::to_string(c1 - c0) + args + "}}";
  stream_.write(buf_);
}

void TimelineWriter::counter(const std::string& name, const char* key, double value, uint64_t c) {
  begin_event();
  buf_ += "{\"ph\":\"C\",\"cat\":\"counter\",\"pid\":" + std::to_string(kCountersPid) + ",\"name\":" +
          quoted(name) + ",\"ts\":";
  append_us(buf_, ts_us(c));
  buf_ += ",\"args\":{\"" + std::string(key) + "\":" + trace_number(value, 6) + "}}";
  stream_.write(buf_);
}

void TimelineWriter::memory_totals(uint64_t (&t)[6]) const {
  for (size_t k = 0; k < 6; ++k) t[k] = mem_[k]->total();
}

void TimelineWriter::attach(const hw::ChipProbes& probes) {
  probes_ = &probes;
  for (size_t k = 0; k < 6; ++k) mem_[k] = &probes.counter(std::string(kMemory) + "." + kMemoryLeaves[k]);
  us_per_cycle_ = 1.0 / probes.clock_mhz;
  const uint64_t window = options_.end != UINT64_MAX ? options_.end - options_.begin
                          : probes.estimated_cycles > options_.begin ? probes.estimated_cycles - options_.begin
                                                                     : 1;
  period_ = options_.counter_period;
  if (period_ == 0) {  // a power of two giving 1000 .. 2000 samples, at least 16 cycles
    period_ = 16;
    while (period_ * 2000 < window) period_ *= 2;
  }
  fill_sum_.assign(probes.buffers.size(), 0);

  stream_.write("{\"traceEvents\":[\n");
  auto meta = [&](const char* what, int pid, int tid, const std::string& key, const std::string& value) {
    begin_event();
    buf_ += "{\"ph\":\"M\",\"cat\":\"__metadata\",\"name\":\"" + std::string(what) + "\",\"pid\":" + std::to_string(pid) +
            (tid ? ",\"tid\":" + std::to_string(tid) : std::string()) + ",\"args\":{\"" + key + "\":" + value + "}}";
    stream_.write(buf_);
  };
  meta("process_name", kUnitsPid, 0, "name", quoted("pipeline units (" + std::to_string(probes.pipelines) + " lanes)"));
  meta("process_sort_index", kUnitsPid, 0, "sort_index", "1");
  meta("process_name", kCountersPid, 0, "name", quoted("buffers and memory"));
  meta("process_sort_index", kCountersPid, 0, "sort_index", "2");
  meta("thread_name", kUnitsPid, kSectionsTid, "name", quoted("sections"));
  meta("thread_sort_index", kUnitsPid, kSectionsTid, "sort_index", "0");
  units_.resize(probes.units.size());
  for (size_t k = 0; k < units_.size(); ++k) {
    Unit& u = units_[k];
    u.trace = &probes.units[k];
    u.tid_planes = int(2 * k + 1);
    u.tid_stalls = int(2 * k + 2);
    meta("thread_name", kUnitsPid, u.tid_planes, "name", quoted(u.trace->name + " planes"));
    meta("thread_sort_index", kUnitsPid, u.tid_planes, "sort_index", std::to_string(u.tid_planes));
    meta("thread_name", kUnitsPid, u.tid_stalls, "name", quoted(u.trace->name + " stalls"));
    meta("thread_sort_index", kUnitsPid, u.tid_stalls, "sort_index", std::to_string(u.tid_stalls));
  }
  if (options_.begin == 0) baseline();
}

void TimelineWriter::baseline() {
  for (Unit& u : units_) {
    const hw::Activity& a = *u.trace->activity;
    const uint64_t v[4] = {a.busy, a.starved, a.blocked, a.stalled};
    std::copy(v, v + 4, u.prev);
    u.state = kIdle;
    u.state_start = options_.begin;
  }
  memory_totals(mem_at_);
  period_start_ = options_.begin;
  section_ = probes_->section();
  section_start_ = options_.begin;
}

void TimelineWriter::step(uint64_t now) {
  for (Unit& u : units_) {
    const hw::Activity& a = *u.trace->activity;
    const uint64_t v[4] = {a.busy, a.starved, a.blocked, a.stalled};
    const State s = v[0] != u.prev[0]   ? kBusy
                    : v[1] != u.prev[1] ? kStarved
                    : v[2] != u.prev[2] ? kBlocked
                    : v[3] != u.prev[3] ? kStalled
                                        : kIdle;
    if (s != u.state) {
      close_stall(u, now);
      u.state = s;
      u.state_start = now;
    }
    if (s == kBusy) {
      ++u.period_busy;
      const int p = u.trace->plane();
      if (p != -1 && p != u.plane) {
        close_plane(u);
        u.plane = p;
        u.plane_start = now;
        std::copy(u.prev, u.prev + 4, u.at_start);
      }
      u.last_busy = now;
      std::copy(v, v + 4, u.at_last_busy);
    }
    std::copy(v, v + 4, u.prev);
  }
  const int section = probes_->section();
  if (section != section_) {
    span("section", kUnitsPid, kSectionsTid, "section " + std::to_string(section_), section_start_, now, "");
    section_ = section;
    section_start_ = now;
  }
  for (size_t b = 0; b < fill_sum_.size(); ++b) fill_sum_[b] += probes_->buffers[b].fill();
  if (now + 1 - period_start_ == period_) emit_counters(now + 1);
  if (now + 1 == options_.end) close_all(now + 1);
}

void TimelineWriter::close_stall(Unit& u, uint64_t end) {
  if (u.state == kIdle || u.state == kBusy || end == u.state_start) return;
  if (end - u.state_start < options_.min_stall) {
    ++dropped_;
    dropped_cycles_ += end - u.state_start;
    return;
  }
  span("stall", kUnitsPid, u.tid_stalls, kStateName[u.state], u.state_start, end, "");  // causes: in the metadata
}

void TimelineWriter::close_plane(Unit& u) {
  if (u.plane == -1) return;
  const uint64_t* a = u.at_start;
  const uint64_t* b = u.at_last_busy;
  std::string args = ",\"busy\":" + std::to_string(b[0] - a[0]) + ",\"starved\":" + std::to_string(b[1] - a[1]) +
                     ",\"blocked\":" + std::to_string(b[2] - a[2]) + ",\"stalled\":" + std::to_string(b[3] - a[3]);
  std::string name = "flush";
  if (u.plane != hw::kFlushPlane) {
    name = "plane " + std::to_string(u.plane);
    args += ",\"plane\":" + std::to_string(u.plane) + ",\"slice\":" + std::to_string(probes_->slice_of(u.plane));
  }
  span("plane", kUnitsPid, u.tid_planes, name, u.plane_start, u.last_busy + 1, args);
  u.plane = -1;
}

void TimelineWriter::emit_counters(uint64_t end) {
  const uint64_t n = end - period_start_;
  if (n == 0) return;
  const double cycles = double(n);
  const uint64_t c = period_start_;
  for (size_t b = 0; b < fill_sum_.size(); ++b) {
    counter(probes_->buffers[b].name, "entries", double(fill_sum_[b]) / cycles, c);
    fill_sum_[b] = 0;
  }
  uint64_t t[6];
  memory_totals(t);
  const double bytes = double(t[0] - mem_at_[0]);
  counter("voxmem.bandwidth_gbs", "GB/s", bytes / cycles * probes_->clock_mhz / 1000, c);
  const uint64_t hits = t[1] - mem_at_[1], reads = hits + t[2] - mem_at_[2];
  if (reads) counter("voxmem.row_hit_rate", "fraction", double(hits) / double(reads), c);
  // One counter, one series per command stat: "voxmem" + ".row_hits" is the stat.
  begin_event();
  buf_ += "{\"ph\":\"C\",\"cat\":\"counter\",\"pid\":" + std::to_string(kCountersPid) + ",\"name\":\"" +
          kMemory + "\",\"ts\":";
  append_us(buf_, ts_us(c));
  for (size_t k = 1; k < 6; ++k)
    buf_ += std::string(k == 1 ? ",\"args\":{\"" : ",\"") + kMemoryLeaves[k] + "\":" +
            std::to_string(t[k] - mem_at_[k]);
  buf_ += "}}";
  stream_.write(buf_);
  std::copy(t, t + 6, mem_at_);
  for (Unit& u : units_) {
    counter(u.trace->name + ".busy", "fraction", double(u.period_busy) / cycles, c);
    u.period_busy = 0;
  }
  period_start_ = end;
}

void TimelineWriter::close_all(uint64_t end) {
  if (closed_) return;
  closed_ = true;
  for (Unit& u : units_) {
    close_stall(u, end);
    close_plane(u);
  }
  if (section_ >= 0) span("section", kUnitsPid, kSectionsTid, "section " + std::to_string(section_), section_start_, end, "");
  emit_counters(end);
}

void TimelineWriter::finish(uint64_t cycles) {
  if (options_.begin < cycles) close_all(std::min(cycles, options_.end));
  nlohmann::json meta = options_.metadata_json.empty() ? nlohmann::json::object()
                                                       : nlohmann::json::parse(options_.metadata_json);
  meta["window"] = {{"begin_cycle", options_.begin}, {"end_cycle", std::min(cycles, options_.end)}};
  meta["time_origin"] = {{"cycle", options_.begin},
                         {"note", "ts and dur are µs at the modelled clock; ts 0 is the window's first cycle, as "
                                  "time 0 of the VCD; args.cycle is the absolute cycle"}};
  meta["cycles"] = cycles;
  meta["clock_mhz"] = probes_->clock_mhz;
  meta["counter_period_cycles"] = period_;
  nlohmann::json causes = nlohmann::json::object();
  for (const Unit& u : units_)
    causes[u.trace->name] = {{"starved", u.trace->starved}, {"blocked", u.trace->blocked},
                             {"stalled", "injected random stall"}};
  meta["stall_causes"] = causes;
  meta["stall_spans"] = {{"min_cycles", options_.min_stall},
                         {"dropped", dropped_},
                         {"dropped_cycles", dropped_cycles_},
                         {"note", "stall spans shorter than min_cycles are not in traceEvents; the plane spans' "
                                  "args and the busy counters still count their cycles"}};
  stream_.write("\n],\n\"metadata\":" + meta.dump() + "}\n");
}

}  // namespace vpsim
