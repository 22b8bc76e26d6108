// One name per quantity (docs/traces.md, "Names"): every counter a trace shows
// (VCD increases and totals, the timeline's counters, the CSV's columns,
// ChipProbes' counters) is the stat of exactly that name in stats.json, with
// the same value at the end, or one of the documented sums; every FIFO, SRAM
// and pipeline unit of the stats is in the trace set and every FIFO signal or
// buffer of the trace set is a FIFO of the stats. The check runs on a real
// traced run, and on that run's names with one drift put in, to show it fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "golden/frame/frame.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"
#include "hwmodel/chip.h"
#include "tests/command_util.h"
#include "traces/files/atomic_file.h"
#include "traces/trace_set.h"
#include "traces/vcd_writer.h"

namespace vpsim {
namespace {

using vpsim::test::slurp;

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}
std::string before(const std::string& s, const std::string& tail) { return s.substr(0, s.size() - tail.size()); }

// What one traced run names, read at its end.
struct Names {
  struct Signal {
    std::string name;
    sim::Probe::Kind kind;
    uint64_t value;  // an increase's counter total; a level's value
  };
  struct Buffer {
    std::string name;
    uint64_t capacity;
    bool fill_is_signal;  // in every cycle its fill was the value of the signal of its name
  };
  std::vector<Signal> signals;
  std::vector<Buffer> buffers;
  std::vector<std::pair<std::string, uint64_t>> counters;  // ChipProbes::counters, totals
  std::vector<std::string> units;
  std::vector<std::string> csv_columns;                            // after start_cycle, cycles
  std::map<std::string, std::set<std::string>> timeline_counters;  // name -> its series (args)
  std::map<std::string, double> stats;
  uint64_t samples = 0, sram_bits = 0;  // the summary's
  std::vector<sim::Clock::Part> parts;  // every component the chip built (the clock's census)

  const Signal* signal(const std::string& n) const {
    for (const Signal& s : signals)
      if (s.name == n) return &s;
    return nullptr;
  }
  bool stat(const std::string& n) const { return stats.count(n) != 0; }
  // The stat of that name, or a documented sum: "samples" is the summary's;
  // "<m>.reads" of an SDRAM module (or of the memory) is its row hits + row
  // misses; "<s>.reads" of a banked SRAM is the sum of "<s>.bank<q>.reads".
  std::optional<double> value_of(const std::string& n) const {
    if (stat(n)) return stats.at(n);
    if (n == "samples") return double(samples);
    if (ends_with(n, ".reads")) {
      const std::string x = before(n, ".reads");
      if (stat(x + ".row_hits") && stat(x + ".row_misses"))
        return stats.at(x + ".row_hits") + stats.at(x + ".row_misses");
      if (stat(x + ".bank0.reads")) {
        double sum = 0;
        for (int q = 0; stat(x + ".bank" + std::to_string(q) + ".reads"); ++q)
          sum += stats.at(x + ".bank" + std::to_string(q) + ".reads");
        return sum;
      }
    }
    return std::nullopt;
  }
};

// Every drift of the rules, one line each (empty: none).
std::vector<std::string> drifts(const Names& n) {
  std::vector<std::string> out;
  auto fail = [&](const std::string& what) { out.push_back(what); };
  auto counter = [&](const std::string& where, const std::string& name, double value) {
    const std::optional<double> v = n.value_of(name);
    if (!v)
      fail(where + " '" + name + "' is a counter but no stat has its name");
    else if (*v != value)
      fail(where + " '" + name + "' ends at " + std::to_string(value) + ", its stat at " + std::to_string(*v));
  };
  for (const Names::Signal& s : n.signals) {
    if (s.kind != sim::Probe::Kind::Level) counter("signal", s.name, double(s.value));
    if (ends_with(s.name, ".count") && !n.stat(before(s.name, ".count") + ".pushes"))
      fail("signal '" + s.name + "' is a FIFO's count but no FIFO of the stats is '" + before(s.name, ".count") + "'");
  }
  for (const auto& [stat, v] : n.stats) {
    if (ends_with(stat, ".pushes") && n.stat(before(stat, ".pushes") + ".capacity")) {  // a FIFO
      const std::string f = before(stat, ".pushes");
      for (const char* leaf : {".count", ".valid", ".ready"})
        if (!n.signal(f + leaf)) fail("FIFO '" + f + "' of the stats has no signal '" + f + leaf + "'");
      const auto b =
          std::find_if(n.buffers.begin(), n.buffers.end(), [&](const auto& x) { return x.name == f + ".count"; });
      if (b == n.buffers.end())
        fail("FIFO '" + f + "' of the stats has no timeline buffer '" + f + ".count'");
      else if (double(b->capacity) != n.stats.at(f + ".capacity"))
        fail("buffer '" + b->name + "' has capacity " + std::to_string(b->capacity) + ", its FIFO's stat another");
    }
    if (ends_with(stat, ".writes") && n.stat(before(stat, ".writes") + ".storage_bits")) {  // an SRAM
      const std::string m = before(stat, ".writes");
      for (const char* leaf : {".reads", ".writes"}) {
        const Names::Signal* s = n.signal(m + leaf);
        if (!s || s->kind != sim::Probe::Kind::Increase)
          fail("SRAM '" + m + "' of the stats has no signal '" + m + leaf + "'");
      }
    }
  }
  // Every FIFO, SRAM and unit the chip built is in the stats and the traces:
  // one left out of a unit's registration (or a unit left out of the chip's
  // list) is loud here. The rules above then check each one's names.
  auto has_prefix = [](const auto& names, const std::string& p) {
    return std::any_of(names.begin(), names.end(), [&](const auto& x) {
      if constexpr (requires { x.first; }) return x.first.rfind(p, 0) == 0;
      else return x.name.rfind(p, 0) == 0;
    });
  };
  for (const sim::Clock::Part& c : n.parts) {
    const std::string kind = c.kind;
    if (kind == "fifo" && !n.stat(c.name + ".pushes")) fail("FIFO '" + c.name + "' of the chip is not in the stats");
    if (kind == "sram" && !n.stat(c.name + ".storage_bits"))
      fail("SRAM '" + c.name + "' of the chip is not in the stats");
    if (kind == "unit" && !has_prefix(n.stats, c.name + "."))
      fail("unit '" + c.name + "' of the chip has no stats");
    if (!has_prefix(n.signals, c.name + ".")) fail(kind + " '" + c.name + "' of the chip has no trace signals");
  }
  for (const std::string& u : n.units)
    for (const char* a : {".busy", ".starved", ".blocked", ".stalled"}) {
      if (!n.stat(u + a)) fail("unit '" + u + "' has no stat '" + u + a + "'");
      if (!n.signal(u + a)) fail("unit '" + u + "' has no signal '" + u + a + "'");
    }
  for (const Names::Buffer& b : n.buffers) {
    const Names::Signal* s = n.signal(b.name);
    if (!s || s->kind != sim::Probe::Kind::Level)
      fail("buffer '" + b.name + "' is not the level signal of its name");
    else if (!b.fill_is_signal)
      fail("buffer '" + b.name + "' differs from the signal of its name");
  }
  for (const auto& [name, total] : n.counters) counter("ChipProbes counter", name, double(total));
  for (const std::string& c : n.csv_columns)
    if (!n.value_of(c)) fail("CSV column '" + c + "' is no stat");
  for (const auto& [name, series] : n.timeline_counters) {
    if (series.size() == 1) {  // a buffer's fill (its signal), or a stat over the period
      if (!n.signal(name) && !n.stat(name)) fail("timeline counter '" + name + "' is no stat and no signal");
    } else {
      for (const std::string& s : series)  // one counter, a series per stat "<name>.<series>"
        if (!n.value_of(name + "." + s)) fail("timeline counter '" + name + "' series '" + s + "' is no stat");
    }
  }
  // On-chip storage is every FIFO and SRAM of the stats but the voxel memory's
  // (its controller's FIFOs belong to the memory system): a part counted in the
  // summary but missing from the stats shows here.
  double bits = 0;
  for (const auto& [stat, v] : n.stats)
    if (ends_with(stat, ".storage_bits") && stat.rfind("voxmem.", 0) != 0) bits += v;
  if (bits != double(n.sram_bits))
    fail("onchip_sram is " + std::to_string(n.sram_bits) + " bits, the stats' storage_bits add up to " +
         std::to_string(bits));
  return out;
}

// The traces of a run, and what ChipProbes shows, collected at the end.
class Capture : public hw::ChipObserver {
 public:
  Capture(TraceSet& traces, Names& names) : traces_(traces), names_(names) {}
  void attach(const hw::ChipProbes& p) override {
    probes_ = &p;
    traces_.attach(p);
    for (const hw::BufferTrace& b : p.buffers) {
      const sim::Probe* s = nullptr;
      for (const sim::Probe& q : p.signals.probes())
        if (q.name == b.name) s = &q;
      buffer_signal_.push_back(s);
    }
    same_.assign(p.buffers.size(), true);
  }
  void cycle(uint64_t now) override {
    traces_.cycle(now);
    for (size_t k = 0; k < same_.size(); ++k)
      if (!buffer_signal_[k] || buffer_signal_[k]->read() != probes_->buffers[k].fill()) same_[k] = false;
  }
  void finish(uint64_t cycles) override {
    traces_.finish(cycles);
    for (const sim::Probe& p : probes_->signals.probes()) names_.signals.push_back({p.name, p.kind, p.read()});
    for (size_t k = 0; k < same_.size(); ++k)
      names_.buffers.push_back({probes_->buffers[k].name, probes_->buffers[k].capacity, bool(same_[k])});
    for (const hw::CounterTrace& c : probes_->counters) names_.counters.push_back({c.name, c.total()});
    for (const hw::UnitTrace& u : probes_->units) names_.units.push_back(u.name);
  }

 private:
  TraceSet& traces_;
  Names& names_;
  const hw::ChipProbes* probes_ = nullptr;
  std::vector<const sim::Probe*> buffer_signal_;
  std::vector<bool> same_;
};

class TraceNames : public vpsim::test::ScratchDirTest {
 protected:
  // A traced run of `hw` with a timeline and a CSV, and every name it shows.
  Names run(const hw::HwConfig& hw) {
    TraceOptions o;
    o.timeline = (dir_ / "t.json").string();
    o.csv = (dir_ / "s.csv").string();
    o.command = "trace_names_test";
    const Volume vol = load_volume("builtin:marschner-lobb?dims=20x17x15&bits=12");
    const FrameSetup frame = make_frame(default_scene(), vol);
    std::ostringstream notes;
    Names n;
    TraceSet traces(o, notes);
    Capture capture(traces, n);
    const hw::ChipResult r = hw::simulate(hw, frame, vol, {}, &capture);
    FileSet files;
    traces.commit(files);
    files.commit();
    for (const auto& e : r.stats) n.stats[e.name] = e.value;
    n.samples = r.samples;
    n.sram_bits = r.sram_bits;
    n.parts = r.parts;
    std::istringstream csv(slurp(dir_ / "s.csv"));
    for (std::string line; std::getline(csv, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream cols(line);
      bool counted = false;
      for (std::string c; std::getline(cols, c, ',');) {
        if (counted) n.csv_columns.push_back(c);
        counted |= c == "cycles";
      }
      break;
    }
    const nlohmann::json timeline = nlohmann::json::parse(slurp(dir_ / "t.json"));
    for (const nlohmann::json& e : timeline["traceEvents"])
      if (e["ph"] == "C")
        for (const auto& [k, v] : e["args"].items()) n.timeline_counters[e["name"].get<std::string>()].insert(k);
    return n;
  }
};

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += "\n  " + x;
  return s;
}

TEST_F(TraceNames, EveryTracedCounterIsTheStatOfItsName) {
  hw::HwConfig sectioned;
  sectioned.pipelines = 2;
  sectioned.section_width = 7;
  sectioned.stall_rate = 0.02;
  for (const hw::HwConfig& hw : {hw::HwConfig{}, sectioned}) {
    SCOPED_TRACE("pipelines " + std::to_string(hw.pipelines) + ", section_width " + std::to_string(hw.section_width));
    const Names n = run(hw);
    // The run shows each kind the rules cover, so none holds vacuously.
    ASSERT_GT(n.signals.size(), 100u);
    ASSERT_GE(n.buffers.size(), 10u);
    ASSERT_GE(n.csv_columns.size(), 30u);
    ASSERT_GE(n.timeline_counters.size(), 15u);
    ASSERT_EQ(n.units.size(), 6u);
    EXPECT_TRUE(n.signal("compositing.pixels_written") && n.signal("compositing.pixels_written")->value > 0);
    EXPECT_EQ(joined(drifts(n)), "");
  }
}

// The GTKWave view names its signals too; one it names that the vp500 chip
// lacks would silently drop out of the view.
TEST_F(TraceNames, TheVcdViewShowsSignalsOfTheChip) {
  const Names n = run(hw::HwConfig{});
  size_t shown = 0;
  for (const VcdViewGroup& g : vcd_view_groups())
    for (const std::string& name : g.signals) {
      EXPECT_TRUE(n.signal(name)) << g.heading << ": " << name;
      ++shown;
    }
  EXPECT_GT(shown, 30u);
}

// The check on the same run's names with one drift each: every one is found.
TEST_F(TraceNames, EachKindOfDriftFails) {
  const Names good = run(hw::HwConfig{});
  ASSERT_EQ(joined(drifts(good)), "");
  auto rename_signal = [](Names& n, const std::string& from, const std::string& to) {
    for (Names::Signal& s : n.signals)
      if (s.name == from) s.name = to;
  };
  const std::pair<std::string, std::function<void(Names&)>> cases[] = {
      {"a counter under a name of its own",
       [&](Names& n) { rename_signal(n, "compositing.pixels_written", "compositing.rays_flushed"); }},
      {"an increase under a short name", [&](Names& n) { rename_signal(n, "voxmem.m0.activates", "voxmem.m0.act"); }},
      {"a FIFO's signals under another name",
       [&](Names& n) {
         for (const char* l : {".count", ".valid", ".ready"})
           rename_signal(n, std::string("link.shaded") + l, std::string("link.shade") + l);
       }},
      {"a FIFO left out of the trace set",
       [&](Names& n) {
         std::erase_if(n.signals, [](const Names::Signal& s) { return s.name.rfind("gradient.beam_fifo2.", 0) == 0; });
       }},
      {"a FIFO left out of the stats",
       [&](Names& n) { std::erase_if(n.stats, [](const auto& e) { return e.first.rfind("link.samples.", 0) == 0; }); }},
      {"a unit left out of the chip's list",
       [&](Names& n) {
         std::erase_if(n.stats, [](const auto& e) { return e.first.rfind("shading.", 0) == 0; });
         std::erase_if(n.signals, [](const Names::Signal& x) { return x.name.rfind("shading.", 0) == 0; });
         std::erase(n.units, "shading");
       }},
      {"an SRAM left out of the stats",
       [&](Names& n) {
         std::erase_if(n.stats, [](const auto& e) { return e.first.rfind("compositor.ray_states.", 0) == 0; });
       }},
      {"an SRAM left out of the trace set",
       [&](Names& n) { rename_signal(n, "compositor.ray_states.writes", "compositor.states.writes"); }},
      {"a signal that counts something else",
       [&](Names& n) {
         for (Names::Signal& s : n.signals)
           if (s.name == "loader.bursts_requested") ++s.value;
       }},
      {"a buffer named apart from its signal",
       [&](Names& n) {
         for (Names::Buffer& b : n.buffers)
           if (b.name == "loader.slots_used") b.name = "slices.slots_used";
       }},
      {"a CSV column named apart from its stat",
       [&](Names& n) {
         std::replace(n.csv_columns.begin(), n.csv_columns.end(), std::string("voxmem.bytes"),
                      std::string("bytes_read"));
       }},
      {"a timeline counter named apart",
       [&](Names& n) {
         n.timeline_counters["fill link.samples"] = n.timeline_counters.at("link.samples.count");
         n.timeline_counters.erase("link.samples.count");
       }},
      {"a timeline series named apart",
       [&](Names& n) {
         n.timeline_counters.at("voxmem").erase("activates");
         n.timeline_counters.at("voxmem").insert("activate");
       }},
      {"storage counted but not in the stats", [&](Names& n) { n.sram_bits += 32; }},
  };
  for (const auto& [what, drift] : cases) {
    Names n = good;
    drift(n);
    EXPECT_FALSE(drifts(n).empty()) << what;
  }
}

}  // namespace
}  // namespace vpsim
