// Traces (docs/traces.md): every format is parsed back and checked, the VCD
// also through GTKWave's vcd2fst / fst2vcd; selection by signal pattern and
// cycle window; bad flags exit 2 naming the flag; and tracing changes no cycle,
// statistic or bit.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "golden/input/errors.h"
#include "golden/frame/frame.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"
#include "hwmodel/chip.h"
#include "hwmodel/object_order/sections.h"
#include "tests/vcd_check.h"
#include "traces/trace_set.h"
#include "traces/vcd_writer.h"

#include "tests/command_util.h"

namespace vpsim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using vpsim::test::slurp;

class Traces : public vpsim::test::ScratchDirTest {
 protected:
  struct Run {
    hw::ChipResult result;
    std::string notes;
    double stat(const std::string& name) const {
      for (const auto& e : result.stats)
        if (e.name == name) return e.value;
      ADD_FAILURE() << "no stat " << name;
      return -1;
    }
  };
  // Simulates `volume` with the traces of `o` (paths relative to the test's directory).
  Run simulate(TraceOptions o, hw::HwConfig hw = {}, const std::string& volume = "builtin:sphere?n=16") {
    for (std::string* p : {&o.vcd, &o.timeline, &o.csv})
      if (!p->empty()) *p = (dir_ / *p).string();
    o.command = "traces_test";
    o.hw_path = (dir_ / "hw.toml").string();
    o.scene_path = (dir_ / "scene.toml").string();
    const Volume vol = load_volume(volume);
    const FrameSetup frame = make_frame(default_scene(), vol);
    std::ostringstream notes;
    Run r;
    TraceSet traces(o, notes);
    r.result = hw::simulate(hw, frame, vol, {}, traces.empty() ? nullptr : &traces);
    FileSet files;
    traces.commit(files);
    files.commit();
    r.notes = notes.str();
    return r;
  }
};

// ------------------------------------------------------------------ VCD

// The checker itself: a good file passes, each broken variant is caught.
TEST(VcdChecker, RejectsEveryBrokenRule) {
  const std::string head =
      "$date x $end $version y $end $timescale 1 ns $end $scope module a $end $var wire 1 ! b $end "
      "$var wire 3 \" c $end $upscope $end $enddefinitions $end\n";
  const std::string good = head + "#0 $dumpvars 0! b101 \" $end #8 1! #16 b0 \" 0!\n";
  const test::VcdFile ok = test::read_vcd(good, true);
  EXPECT_TRUE(ok.errors.empty()) << ok.errors.front();
  EXPECT_EQ(ok.changes.at("a.c").size(), 2u);
  const std::pair<std::string, std::string> bad[] = {
      {head + "#0 $dumpvars 0! b101 \" $end #8 1% ", "undeclared"},
      {head + "#0 $dumpvars 0! b101 \" $end #8 1! #8 0! ", "not after"},
      {head + "#0 $dumpvars 0! b101 \" $end #16 1! #8 0! ", "not after"},
      {head + "#0 $dumpvars 0! b1010 \" $end ", "wider than"},
      {head + "#0 $dumpvars 0! 1\" $end ", "scalar change"},
      {head + "#5 $dumpvars 0! b1 \" $end ", "not #0"},
      {head + "$dumpvars 0! b1 \" $end #0 ", "before"},
      {head + "#0 $dumpvars 0! $end ", "$dumpvars 0 times"},
      {head + "#0 $dumpvars 0! b1 \" $end #8 0! ", "repeated value"},
      {head + "#0 $dumpvars 0! b12 \" $end ", "bad value digit"},
      {"$timescale 8 ns $end $scope module a $end $var wire 1 ! b $end $upscope $end $enddefinitions $end #0 "
       "$dumpvars 0! $end",
       "bad $timescale"},
      {"$date x $end $version y $end $timescale 1 ns $end $scope module a $end $var wire 1 ! b $end "
       "$enddefinitions $end #0 $dumpvars 0! $end",
       "unclosed $scope"},
  };
  for (const auto& [text, why] : bad) {
    const test::VcdFile f = test::read_vcd(text, true);
    bool found = false;
    for (const std::string& e : f.errors) found |= e.find(why) != std::string::npos;
    EXPECT_TRUE(found) << "expected '" << why << "' for: " << text;
  }
}

TEST_F(Traces, VcdIsValidAndItsSignalsAddUpToTheStats) {
  TraceOptions o;
  o.vcd = "all.vcd";
  const Run r = simulate(o);
  const test::VcdFile f = test::read_vcd(slurp(dir_ / "all.vcd"), true);
  ASSERT_TRUE(f.errors.empty()) << f.errors.front() << " (+" << f.errors.size() - 1 << ")";
  EXPECT_EQ(f.timescale, "1 ns");
  EXPECT_NE(f.comment.find("hw.toml"), std::string::npos) << "the VCD names the resolved config";
  EXPECT_NE(r.notes.find("at most"), std::string::npos) << r.notes;  // the size bound, said first
  const uint64_t period = 8, end = r.result.cycles * period;
  EXPECT_EQ(f.last_time, end);  // the final time stamp closes the last cycle
  // Per-cycle increases integrate to the counters of stats.json.
  for (const char* unit : {"interp.sequencer", "interp.lerp_i", "interp.lerp_jk", "gradient", "shading", "compositing"})
    for (const char* a : {"busy", "starved", "blocked"}) {
      const std::string n = std::string(unit) + "." + a;
      EXPECT_EQ(double(test::integrate(f.changes.at(n), end, period)), r.stat(n)) << n;
    }
  uint64_t reads = 0, acts = 0;
  for (int m = 0; m < 4; ++m) {
    reads += test::integrate(f.changes.at("voxmem.m" + std::to_string(m) + ".reads"), end, period);
    acts += test::integrate(f.changes.at("voxmem.m" + std::to_string(m) + ".activates"), end, period);
  }
  EXPECT_EQ(double(reads), r.stat("voxmem.row_hits") + r.stat("voxmem.row_misses"));
  EXPECT_EQ(double(acts), r.stat("voxmem.activates"));
  EXPECT_EQ(double(test::integrate(f.changes.at("loader.bursts_requested"), end, period)),
            r.stat("loader.bursts_requested"));
  // The GTKWave save file beside it shows only signals the VCD declares, by GTKWave's names.
  std::set<std::string> gtkwave_names;
  for (const auto& [id, v] : f.vars)
    gtkwave_names.insert(v.type == "wire" && v.width > 1 ? v.name + "[" + std::to_string(v.width - 1) + ":0]" : v.name);
  std::istringstream save(slurp(dir_ / "all.gtkw"));
  size_t shown = 0;
  for (std::string line; std::getline(save, line);) {
    if (line.empty() || std::string("@[*-").find(line[0]) != std::string::npos) continue;
    EXPECT_TRUE(gtkwave_names.count(line)) << line;
    ++shown;
  }
  EXPECT_GT(shown, 30u);
  // Every lane and unit has its scope.
  for (const char* n : {"pipe0.shaded.valid", "pipe3.columns.column", "link.samples.count", "voxmem.m2.bank1.row",
                        "interp.sequencer.beam", "slices.bank0.reads", "gradient.beam_fifo2.count"})
    EXPECT_TRUE(f.changes.count(n)) << n;
}

// Every signal's width holds every value it takes, for every lane count, with and
// without sections: planes_done counts the planes of every section (it once had
// the width of one section's), and the ray-state SRAM has a port more than P (at
// P = 1 its read count once outgrew its 1 bit). Either overflow stopped the run.
TEST_F(Traces, VcdWidthsHoldEveryValueForEveryLaneCountAndSectioning) {
  const std::string volume = "builtin:marschner-lobb?dims=20x17x15&bits=12";
  const FrameSetup frame = make_frame(default_scene(), load_volume(volume));
  for (const int pipelines : {1, 2, 16})
    for (const int width : {0, 7}) {
      SCOPED_TRACE("P = " + std::to_string(pipelines) + ", section_width " + std::to_string(width));
      TraceOptions o;
      o.vcd = "w.vcd";
      hw::HwConfig h;
      h.pipelines = pipelines;
      h.section_width = width;
      simulate(o, h, volume);
      const test::VcdFile f = test::read_vcd(slurp(dir_ / "w.vcd"), true);
      ASSERT_TRUE(f.errors.empty()) << f.errors.front();
      std::vector<int> order(size_t(frame.planes));
      std::iota(order.begin(), order.end(), 0);
      const size_t sections = hw::make_sections(frame, width, pipelines, order).size();
      EXPECT_EQ(sections, width ? 3u : 1u);
      const auto& done = f.changes.at("interp.sequencer.planes_done");
      ASSERT_FALSE(done.empty());
      EXPECT_EQ(std::stoull(done.back().second, nullptr, 2), uint64_t(frame.planes) * uint64_t(sections));
    }
}

TEST_F(Traces, VcdRoundTripsThroughFstPreservingEveryChange) {
  ASSERT_EQ(std::system("command -v vcd2fst > /dev/null && command -v fst2vcd > /dev/null"), 0)
      << "vcd2fst and fst2vcd are missing: install Debian's gtkwave package (tools/setup does)";
  TraceOptions o;
  o.vcd = "a.vcd";
  o.window = "200:1400";
  o.timeline = "ignored.json";  // two traces at once
  simulate(o, [] {
    hw::HwConfig h;
    h.stall_rate = 0.05;  // stalls and back-pressure: more changes
    return h;
  }());
  const std::string a = (dir_ / "a.vcd").string(), fst = (dir_ / "a.fst").string(), b = (dir_ / "b.vcd").string();
  ASSERT_EQ(std::system(("vcd2fst " + a + " " + fst + " > /dev/null 2>&1").c_str()), 0);
  ASSERT_EQ(std::system(("fst2vcd -o " + b + " " + fst + " > /dev/null 2>&1").c_str()), 0);
  const test::VcdFile x = test::read_vcd(slurp(a), true), y = test::read_vcd(slurp(b), false);
  ASSERT_TRUE(x.errors.empty()) << x.errors.front();
  ASSERT_TRUE(y.errors.empty()) << y.errors.front();
  // fst2vcd may rename identifiers and reorder declarations: compare by name.
  EXPECT_EQ(std::multiset<std::string>(x.names.begin(), x.names.end()),
            std::multiset<std::string>(y.names.begin(), y.names.end()));
  size_t changes = 0;
  for (const auto& [name, list] : x.changes) {
    ASSERT_TRUE(y.changes.count(name)) << name;
    EXPECT_EQ(list, y.changes.at(name)) << name;
    changes += list.size();
  }
  EXPECT_GT(changes, 5000u);
}

TEST_F(Traces, VcdSelectsSignalsByPatternAndCyclesByWindow) {
  TraceOptions o;
  o.vcd = "w.vcd";
  o.window = "500:800";
  o.signals = "pipe0.*,chip.cycle,interp.*.busy";
  simulate(o);
  const test::VcdFile f = test::read_vcd(slurp(dir_ / "w.vcd"), true);
  ASSERT_TRUE(f.errors.empty()) << f.errors.front();
  for (const std::string& n : f.names)
    EXPECT_TRUE(n.rfind("pipe0.", 0) == 0 || n == "chip.cycle" || n == "interp.sequencer.busy" ||
                n == "interp.lerp_i.busy" || n == "interp.lerp_jk.busy")
        << n;
  EXPECT_EQ(f.names.size(), 10u + 1u + 3u);  // five links x (column, valid), the cycle, three busy bits
  EXPECT_EQ(f.last_time, 300u * 8u);         // time 0 is cycle 500, the window ends at 800
  // chip.cycle reads the absolute cycle: 500 at time 0, then one per 8 ns.
  const auto& cyc = f.changes.at("chip.cycle");
  ASSERT_EQ(cyc.size(), 300u);
  for (const auto& [t, v] : cyc) ASSERT_EQ(std::stoull(v, nullptr, 2), 500 + t / 8);
}

TEST_F(Traces, VcdRefusesWhatWouldExceedTheLimit) {
  TraceOptions o;
  o.vcd = "big.vcd";
  o.max_mb = 1;
  try {
    simulate(o, {}, "builtin:sphere?n=40");  // refused before cycle 0
    FAIL() << "expected a refusal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--trace-max-mb"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "big.vcd"));
  for (const auto& entry : fs::directory_iterator(dir_)) ADD_FAILURE() << "left behind: " << entry.path();
}

// A trace that outgrows its estimate stops at the limit while the run goes on.
TEST_F(Traces, VcdStopsAtTheLimitWhileWriting) {
  sim::ProbeSet probes;
  uint64_t now = 0;
  probes.add_level("t.fast", 64, "changes every cycle but claims not to", [&] { return now * 0x9e3779b97f4a7c15ull; },
                   0.0);
  VcdOptions o;
  o.path = (dir_ / "grow.vcd").string();
  o.max_bytes = 1000000;
  try {
    VcdWriter w(o);
    std::ostringstream notes;
    w.attach(probes, 125, 1000, notes);
    for (; now < 100000; ++now) w.cycle(now);
    FAIL() << "expected the limit to stop the trace";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--trace-max-mb 1"), std::string::npos) << e.what();
    EXPECT_LT(now, 20000u);
  }
  for (const auto& entry : fs::directory_iterator(dir_)) ADD_FAILURE() << "left behind: " << entry.path();
}

// ------------------------------------------------------------------ timeline

TEST_F(Traces, TimelineParsesBackWithConsistentSpansAndCounters) {
  TraceOptions o;
  o.timeline = "t.json";
  const Run r = simulate(o);
  const json j = json::parse(slurp(dir_ / "t.json"));
  ASSERT_TRUE(j["traceEvents"].is_array());
  // Microseconds, the format's own unit: no displayTimeUnit for viewers to read otherwise.
  EXPECT_FALSE(j.contains("displayTimeUnit"));
  EXPECT_EQ(j["metadata"]["time_origin"]["cycle"], 0);
  EXPECT_EQ(j["metadata"]["config"]["hardware"], (dir_ / "hw.toml").string());
  EXPECT_EQ(j["metadata"]["cycles"], r.result.cycles);
  std::map<std::pair<int, int>, std::string> threads;
  std::map<std::pair<int, int>, std::vector<std::pair<uint64_t, uint64_t>>> spans;
  std::map<std::string, uint64_t> stall_cycles, busy_cycles;  // by "<unit>.<state>"
  size_t counters = 0;
  for (const json& e : j["traceEvents"]) {
    const std::string ph = e.at("ph");
    ASSERT_TRUE(e.contains("cat") && e["cat"].is_string() && !e["cat"].get<std::string>().empty()) << e;
    if (ph == "M" && e["name"] == "thread_name") threads[{e["pid"], e["tid"]}] = e["args"]["name"];
    if (ph == "C") {
      ++counters;
      ASSERT_TRUE(e.contains("ts") && e["args"].is_object() && !e["args"].empty()) << e;
      for (const auto& [k, v] : e["args"].items()) ASSERT_TRUE(v.is_number()) << e;
    }
    if (ph != "X") continue;
    for (const char* k : {"ts", "dur", "pid", "tid", "name"}) ASSERT_TRUE(e.contains(k)) << k << " in " << e;
    const uint64_t c = e["args"]["cycle"], n = e["args"]["cycles"];
    EXPECT_NEAR(e["ts"].get<double>(), double(c) / 125.0, 1e-6) << e;
    EXPECT_NEAR(e["dur"].get<double>(), double(n) / 125.0, 1e-6) << e;
    EXPECT_LE(c + n, r.result.cycles);
    spans[{e["pid"], e["tid"]}].push_back({c, c + n});
    const std::string track = threads.at({e["pid"], e["tid"]});  // named before use
    if (track.size() > 7 && track.substr(track.size() - 7) == " stalls")
      stall_cycles[track.substr(0, track.size() - 7) + "." + e["name"].get<std::string>()] += n;
    if (track.size() > 7 && track.substr(track.size() - 7) == " planes")
      busy_cycles[track.substr(0, track.size() - 7) + ".busy"] += e["args"]["busy"].get<uint64_t>();
  }
  EXPECT_GT(counters, 100u);
  for (auto& [track, list] : spans) {  // spans of one track never overlap
    std::sort(list.begin(), list.end());
    for (size_t k = 1; k < list.size(); ++k)
      ASSERT_LE(list[k - 1].second, list[k].first) << threads[track] << " at cycle " << list[k].first;
  }
  // With every stall span kept, the spans account for each unit's stats exactly.
  for (const char* unit : {"interp.sequencer", "interp.lerp_i", "interp.lerp_jk", "gradient", "shading", "compositing"}) {
    EXPECT_EQ(double(stall_cycles[std::string(unit) + ".starved"]), r.stat(std::string(unit) + ".starved")) << unit;
    EXPECT_EQ(double(stall_cycles[std::string(unit) + ".blocked"]), r.stat(std::string(unit) + ".blocked")) << unit;
    EXPECT_EQ(double(busy_cycles[std::string(unit) + ".busy"]), r.stat(std::string(unit) + ".busy")) << unit;
  }
  EXPECT_EQ(j["metadata"]["stall_spans"]["dropped"], 0);
}

TEST_F(Traces, TimelineWindowClipsSpansAndDropsShortStalls) {
  TraceOptions o;
  o.timeline = "t.json";
  o.window = "300:900";
  o.min_stall = 3;
  o.counter_period = 50;
  simulate(o);
  const json j = json::parse(slurp(dir_ / "t.json"));
  size_t x = 0;
  std::set<double> samples;
  for (const json& e : j["traceEvents"]) {
    ASSERT_TRUE(e.contains("cat")) << e;
    if (e["ph"] == "C") {
      samples.insert(e["ts"].get<double>());
      EXPECT_GE(e["ts"].get<double>(), -1e-9);  // time 0 is the window's first cycle, as in the VCD
    }
    if (e["ph"] != "X") continue;
    ++x;
    const uint64_t b = e["args"]["cycle"], n = e["args"]["cycles"];
    EXPECT_NEAR(e["ts"].get<double>(), double(b - 300) / 125.0, 1e-6) << e;
    EXPECT_GE(b, 300u);
    EXPECT_LE(b + n, 900u);
    if (e["name"] == "starved" || e["name"] == "blocked") {
      EXPECT_GE(n, 3u) << e;
    }
  }
  EXPECT_GT(x, 10u);
  EXPECT_EQ(samples.size(), 12u);  // 600 cycles / 50 = 12 counter samples
  EXPECT_GT(j["metadata"]["stall_spans"]["dropped"].get<int>(), 0);
  EXPECT_EQ(j["metadata"]["counter_period_cycles"], 50);
  EXPECT_EQ(j["metadata"]["window"]["begin_cycle"], 300);
}

// ------------------------------------------------------------------ CSV

// Without sectioning and with 3 sections of 7 columns (20 columns).
TEST_F(Traces, CsvHasUnitsAndItsRowsAddUpToTheFrame) {
  for (const int width : {0, 7}) {
    SCOPED_TRACE("section_width " + std::to_string(width));
    const int sections = width ? 3 : 1;
    TraceOptions o;
    o.csv = "s.csv";
    hw::HwConfig h;
    h.stall_rate = 0.02;
    h.section_width = width;
    const Run r = simulate(o, h, "builtin:marschner-lobb?dims=20x17x15&bits=12");
    std::istringstream in(slurp(dir_ / "s.csv"));
    std::vector<std::string> columns, units;
    std::vector<std::vector<uint64_t>> rows;
    bool names_config = false;
    for (std::string line; std::getline(in, line);) {
      auto split = [](const std::string& s) {
        std::vector<std::string> v;
        std::istringstream ss(s);
        for (std::string c; std::getline(ss, c, ',');) v.push_back(c);
        return v;
      };
      if (line.rfind("# units: ", 0) == 0) units = split(line.substr(9));
      else if (line[0] == '#') names_config |= line.find("hw.toml") != std::string::npos;
      else if (columns.empty()) columns = split(line);
      else {
        std::vector<uint64_t> v;
        for (const std::string& c : split(line)) v.push_back(std::stoull(c));
        ASSERT_EQ(v.size(), columns.size()) << line;
        rows.push_back(v);
      }
    }
    EXPECT_TRUE(names_config);
    ASSERT_EQ(units.size(), columns.size());
    const auto col = [&](const std::string& n) {
      const auto it = std::find(columns.begin(), columns.end(), n);
      EXPECT_NE(it, columns.end()) << n;
      return size_t(it - columns.begin());
    };
    EXPECT_EQ(units[col("cycles")], "cycles");
    EXPECT_EQ(units[col("voxmem.bytes")], "bytes");
    const Volume vol = load_volume("builtin:marschner-lobb?dims=20x17x15&bits=12");
    const FrameSetup frame = make_frame(default_scene(), vol);
    ASSERT_EQ(rows.size(), size_t(frame.planes) * size_t(sections));  // planes x sections, in issue order
    for (size_t n = 0; n < rows.size(); ++n) EXPECT_EQ(rows[n][col("section")], n / size_t(frame.planes));
    std::map<std::string, double> sum;
    uint64_t next = 0;
    for (const auto& v : rows) {
      EXPECT_EQ(v[col("start_cycle")], next);  // contiguous, from cycle 0
      next += v[col("cycles")];
      for (size_t k = 0; k < columns.size(); ++k) sum[columns[k]] += double(v[k]);
    }
    EXPECT_EQ(sum["cycles"], double(r.result.cycles));
    // Every counted column adds up to the stat of its name (tests/trace_names_test
    // holds the names; here the sums over the rows).
    for (size_t k = col("cycles") + 1; k < columns.size(); ++k) {
      const std::string& n = columns[k];
      double want = 0;
      if (n == "samples") want = double(r.result.samples);  // the summary's
      else if (n == "slices.reads")  // the banks' reads, summed
        for (const auto& e : r.result.stats)
          want += e.name.rfind("slices.bank", 0) == 0 && e.name.size() > 6 &&
                          e.name.compare(e.name.size() - 6, 6, ".reads") == 0
                      ? e.value
                      : 0;
      else want = r.stat(n);
      EXPECT_EQ(sum[n], want) << n;
    }
  }
}

// ------------------------------------------------------------------ no effect

TEST_F(Traces, TracingChangesNoCycleStatOrBit) {
  for (const int pipelines : {4, 8}) {
    hw::HwConfig h;
    h.pipelines = pipelines;
    h.stall_rate = 0.03;
    const Run off = simulate({}, h);
    TraceOptions o;
    o.vcd = "v.vcd";
    o.timeline = "t.json";
    o.csv = "s.csv";
    const Run on = simulate(o, h);
    EXPECT_EQ(on.result.cycles, off.result.cycles);
    ASSERT_EQ(on.result.stats.size(), off.result.stats.size());
    for (size_t k = 0; k < on.result.stats.size(); ++k)
      EXPECT_EQ(on.result.stats[k].value, off.result.stats[k].value) << on.result.stats[k].name;
    const auto& a = on.result.base_plane.pixels;
    const auto& b = off.result.base_plane.pixels;
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof a[0]), 0) << "base plane bits differ";
  }
}

TEST_F(Traces, IdenticalRunsGiveIdenticalTraces) {
  hw::HwConfig h;
  h.stall_rate = 0.03;
  std::string first[3];
  for (int run = 0; run < 2; ++run) {
    TraceOptions o;
    o.vcd = "v" + std::to_string(run) + ".vcd";
    o.timeline = "t" + std::to_string(run) + ".json";
    o.csv = "s" + std::to_string(run) + ".csv";
    simulate(o, h);
    const std::string files[3] = {slurp(dir_ / o.vcd), slurp(dir_ / o.timeline), slurp(dir_ / o.csv)};
    for (int k = 0; k < 3; ++k) {
      if (run == 0) first[k] = files[k];
      else EXPECT_TRUE(files[k] == first[k]) << "trace " << k << " differs between identical runs";
    }
  }
}

// ------------------------------------------------------------------ the command

using Result = vpsim::test::CommandResult;

Result vpsim(const std::string& args, const fs::path& dir) { return vpsim::test::vpsim_command(args, dir); }

constexpr const char* kSmall = "run --volume 'builtin:sphere?n=16'";

TEST_F(Traces, RunWritesEveryTraceInsideOut) {
  const fs::path out = dir_ / "o";
  const Result r = vpsim(std::string(kSmall) + " --out " + out.string() +
                             " --trace-vcd w.vcd --trace-window 100:600 --trace-signals 'interp.*' "
                             "--trace-timeline t.json --trace-csv s.csv",
                         dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"w.vcd", "w.gtkw", "t.json", "s.csv", "hw.toml", "stats.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_NE(r.err.find("trace: vcd:"), std::string::npos) << r.err;
  const json stats = json::parse(slurp(out / "stats.json"));
  for (const char* f : {"w.vcd", "t.json", "s.csv"})
    EXPECT_NE(std::find(stats["outputs"].begin(), stats["outputs"].end(), f), stats["outputs"].end()) << f;
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

TEST_F(Traces, InterruptWhileTracingLeavesNoFile) {
  const fs::path out = dir_ / "o";
  const pid_t pid = fork();
  if (pid == 0) {  // async-signal-safe calls only until exec
    const int devnull = open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    dup2(devnull, 2);
    execl(VPSIM_BINARY, "vpsim", "run", "--volume", "builtin:shepp-logan?n=128&bits=12", "--out", out.c_str(),
          "--trace-vcd", "t.vcd", "--trace-timeline", "t.json", "--trace-csv", "s.csv", static_cast<char*>(nullptr));
    _exit(127);
  }
  // The traces' temporaries appear before cycle 0: interrupt the run as soon as they do.
  bool streaming = false;
  for (int i = 0; i < 6000 && !streaming; ++i) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out, ec)) streaming |= e.path().string().find(".tmp.") != std::string::npos;
    if (!streaming) usleep(5000);
  }
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(streaming) << "the traced run never started";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 130) << status;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(out, ec)) ADD_FAILURE() << "left behind: " << e.path();
}

TEST_F(Traces, BadTraceFlagsExit2NamingTheFlag) {
  const fs::path out = dir_ / "o";
  const std::string o = " --out " + out.string();
  const std::pair<std::string, std::string> cases[] = {
      {" --trace-vcd w.vcd --trace-window 10:5", "--trace-window"},
      {" --trace-vcd w.vcd --trace-window abc", "--trace-window"},
      {" --trace-timeline t.json --trace-window 5", "--trace-window"},
      {" --trace-vcd w.vcd --trace-window 90000000:", "--trace-window"},  // after the end of the run
      {" --trace-window 0:10", "--trace-window"},                         // no trace to window
      {" --trace-vcd w.vcd --trace-signals 'nomatch*'", "--trace-signals"},
      {" --trace-vcd w.vcd --trace-signals 'pipe0.*,'", "--trace-signals"},
      {" --trace-signals 'pipe0.*'", "--trace-vcd"},  // needs the VCD
      {" --trace-vcd w.vcd --trace-max-mb 1", "--trace-max-mb"},
      {" --trace-vcd w.vcd --trace-max-mb 0", "--trace-max-mb"},
      {" --trace-vcd w.vcd --trace-max-mb x", "--trace-max-mb"},
      {" --trace-timeline t.json --trace-min-stall 0", "--trace-min-stall"},
      {" --trace-csv s.csv --trace-counter-period 5", "--trace-timeline"},
      {" --trace-vcd /nonexistent/dir/w.vcd", "/nonexistent/dir/w.vcd"},
  };
  for (const auto& [flags, named] : cases) {
    const bool big = named == "--trace-max-mb" && flags.find(" 1") != std::string::npos;  // over 1 MB
    const Result r = vpsim((big ? std::string("run --volume 'builtin:sphere?n=40'") : std::string(kSmall)) + o + flags, dir_);
    EXPECT_EQ(r.code, 2) << flags << ": " << r.err;
    EXPECT_NE(r.err.find(named), std::string::npos) << flags << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << flags << ": an output directory was left behind";
    fs::remove_all(out);
  }
}

}  // namespace
}  // namespace vpsim
