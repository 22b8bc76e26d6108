// `vpsim fps` end to end, on small volumes: one row per entry in every format,
// units in the CSV header, published figures, agreement with `vpsim run`,
// errors naming the flag, file or key, and outputs that appear whole or not at all.
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/command_util.h"

namespace {

namespace fs = std::filesystem;

using Result = vpsim::test::CommandResult;

using vpsim::test::slurp;

void spit(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

Result vpsim(const std::string& args, const fs::path& dir) { return vpsim::test::vpsim_command(args, dir); }

// RFC 4180: fields separated by commas, quoted when they hold a comma or a quote.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false, any = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field);
      field.clear();
    } else if (c == '\n') {
      rows.back().push_back(field);
      field.clear();
      rows.emplace_back();
    } else {
      field += c;
    }
    any = true;
  }
  EXPECT_FALSE(quoted) << "unterminated quote";
  if (!any) return {};
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

// The CSV as one map per row, keyed by the header.
std::vector<std::map<std::string, std::string>> csv_rows(const std::string& text) {
  const auto rows = parse_csv(text);
  std::vector<std::map<std::string, std::string>> out;
  if (rows.empty()) return out;
  for (size_t r = 1; r < rows.size(); ++r) {
    EXPECT_EQ(rows[r].size(), rows[0].size()) << "row " << r;
    std::map<std::string, std::string> m;
    for (size_t c = 0; c < rows[0].size() && c < rows[r].size(); ++c) m[rows[0][c]] = rows[r][c];
    out.push_back(m);
  }
  return out;
}

double stats_cycles(const fs::path& stats_json) {
  return nlohmann::json::parse(slurp(stats_json))["summary"]["cycles"]["value"].get<double>();
}

class FpsCommand : public vpsim::test::ScratchDirTest {};

constexpr const char* kVolume = "--volume 'builtin:sphere?n=24'";
const std::vector<std::string> kDefaultEntries = {"vp500",       "vp500-s2",    "vp500-p8",     "vp500-ideal",
                                                  "vp500-sec64", "vp500-nosec", "vp1000-class", "cube4-teramac"};

TEST_F(FpsCommand, DefaultSetOneRowPerEntryInEveryFormat) {
  const fs::path out = dir_ / "o";
  const Result r = vpsim(std::string("fps ") + kVolume + " --format csv --out " + out.string(), dir_);
  ASSERT_EQ(r.code, 0) << r.err;

  // CSV: one row per entry, in the set's order; every numeric column has its unit.
  const auto rows = csv_rows(r.out);
  ASSERT_EQ(rows.size(), kDefaultEntries.size()) << r.out;
  for (size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].at("entry"), kDefaultEntries[i]);
  const auto header = parse_csv(r.out)[0];
  for (const std::string& h : header) {
    const bool text = h == "entry" || h == "hw" || h == "note" || h == "volume_spec" || h == "published_tag" ||
                      h == "published_source";
    if (!text) {
      EXPECT_NE(h.find(" ["), std::string::npos) << "no unit: " << h;
    }
  }
  for (const char* h : {"cycles [cycles]", "frame_time [ms]", "fps [frames/s]", "samples_per_s [samples/s]",
                        "voxmem.bandwidth_gbs [GB/s]", "voxmem.row_hit_rate [%]", "onchip_sram [bits]",
                        "interp.sequencer.starved [%]", "interp.sequencer.blocked [%]", "wall_s [s]"})
    EXPECT_NE(std::find(header.begin(), header.end(), h), header.end()) << h;
  EXPECT_EQ(slurp(out / "fps.csv"), r.out);

  // The published figure of vp500 (any volume size: > 500 M samples/s), and its error.
  const auto& vp500 = rows[0];
  EXPECT_EQ(vp500.at("published_tag"), "S");
  EXPECT_EQ(std::stod(vp500.at("published_samples_per_s [samples/s]")), 500e6);
  EXPECT_NEAR(std::stod(vp500.at("samples_per_s_error [%]")),
              (std::stod(vp500.at("samples_per_s [samples/s]")) / 500e6 - 1) * 100, 1e-6);
  EXPECT_TRUE(rows[2].at("published_tag").empty());  // vp500-p8 has none
  EXPECT_EQ(rows[1].at("supersampling [x]"), "2");
  EXPECT_EQ(rows[2].at("pipelines [pipelines]"), "8");
  EXPECT_EQ(rows.back().at("clock [MHz]"), "0.96");  // cube4-teramac
  for (const auto& row : rows) {
    const double cycles = std::stod(row.at("cycles [cycles]")), mhz = std::stod(row.at("clock [MHz]"));
    EXPECT_NEAR(std::stod(row.at("fps [frames/s]")), mhz * 1e6 / cycles, 1e-6 * mhz * 1e6 / cycles);
    double shares = 0;
    for (const char* s : {"interp.sequencer.busy [%]", "interp.sequencer.starved [%]", "interp.sequencer.blocked [%]",
                          "interp.sequencer.stalled [%]", "drain [%]"})
      shares += std::stod(row.at(s));
    EXPECT_NEAR(shares, 100, 1e-6);
    EXPECT_EQ(row.at("volume [voxels]"), "24x24x24");  // --volume replaces the entries' volumes
  }

  // Markdown: a header, a rule and one row per entry, each with as many cells.
  const std::string md = slurp(out / "fps.md");
  std::istringstream lines(md);
  std::string line;
  std::vector<std::string> table;
  while (std::getline(lines, line))
    if (!line.empty() && line[0] == '|') table.push_back(line);
  ASSERT_EQ(table.size(), 2 + kDefaultEntries.size()) << md;
  const auto cells = [](const std::string& l) { return std::count(l.begin(), l.end(), '|'); };
  for (const std::string& l : table) EXPECT_EQ(cells(l), cells(table[0])) << l;
  for (size_t i = 0; i < kDefaultEntries.size(); ++i) EXPECT_EQ(table[2 + i].rfind("| " + kDefaultEntries[i] + " |", 0), 0u);
  EXPECT_NE(md.find("500 M/s [S]"), std::string::npos);

  // The terminal table: one line per entry.
  const std::string txt = slurp(out / "fps.txt");
  for (const std::string& e : kDefaultEntries) {
    size_t n = 0;
    std::istringstream t(txt);
    while (std::getline(t, line)) n += line.rfind(e + " ", 0) == 0;
    EXPECT_EQ(n, 1u) << e << "\n" << txt;
  }

  // Next to each row its resolved configuration; progress on stderr per entry.
  for (const std::string& e : kDefaultEntries) {
    for (const char* f : {"scene.toml", "hw.toml", "stats.json"}) EXPECT_TRUE(fs::exists(out / e / f)) << e << "/" << f;
    EXPECT_NE(r.err.find("] " + e + ": "), std::string::npos) << r.err;
  }
  for (const auto& p : fs::recursive_directory_iterator(out))
    EXPECT_EQ(p.path().filename().string().find(".tmp."), std::string::npos) << p.path();
}

TEST_F(FpsCommand, AgreesWithRunAndTheResolvedFilesRunAgain) {
  const fs::path out = dir_ / "o";
  const Result r =
      vpsim(std::string("fps ") + kVolume + " --preset vp500-p8 --preset vp500-s2 --format csv --out " + out.string(), dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = csv_rows(r.out);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("entry"), "vp500-p8");
  EXPECT_EQ(rows[1].at("entry"), "vp500-s2");

  // The same configuration through vpsim run: the same cycles.
  const Result p8 = vpsim(std::string("run ") + kVolume + " -H pipelines=8 --out " + (dir_ / "p8").string(), dir_);
  ASSERT_EQ(p8.code, 0) << p8.err;
  const double run_cycles = stats_cycles(dir_ / "p8" / "stats.json");
  EXPECT_EQ(std::stod(rows[0].at("cycles [cycles]")), run_cycles);
  EXPECT_EQ(stats_cycles(out / "vp500-p8" / "stats.json"), run_cycles);
  const auto j = nlohmann::json::parse(slurp(dir_ / "p8" / "stats.json"));
  const double run_fps = j["summary"]["fps"]["value"].get<double>();
  EXPECT_NEAR(std::stod(rows[0].at("fps [frames/s]")), run_fps, 1e-9 * run_fps);  // the CSV has 10 digits

  // The resolved scene and hardware of an entry render the same frame again.
  const Result s2 = vpsim("run --scene " + (out / "vp500-s2" / "scene.toml").string() + " --hw " +
                              (out / "vp500-s2" / "hw.toml").string() + " --out " + (dir_ / "s2").string(),
                          dir_);
  ASSERT_EQ(s2.code, 0) << s2.err;
  EXPECT_EQ(std::stod(rows[1].at("cycles [cycles]")), stats_cycles(dir_ / "s2" / "stats.json"));
}

// docs/traces.md "Names": a CSV column of one stat is named as the stat, with
// the value of that stat (in the column's unit); every other column is
// stats.json's summary, frame or host name, or one of docs/hwmodel.md's
// derived columns; docs/hwmodel.md lists every column.
TEST_F(FpsCommand, CsvColumnsAreNamedAsTheirStats) {
  const fs::path out = dir_ / "o";
  const Result r = vpsim(std::string("fps ") + kVolume + " --preset vp500 --format csv --out " + out.string(), dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto header = parse_csv(r.out)[0];
  const auto row = csv_rows(r.out).at(0);
  const auto j = nlohmann::json::parse(slurp(out / "vp500" / "stats.json"));
  std::map<std::string, std::pair<double, std::string>> stats;  // value, unit
  for (const auto& e : j["stats"]) stats[e["name"]] = {e["value"].get<double>(), e["unit"].get<std::string>()};
  const double cycles = j["summary"]["cycles"]["value"].get<double>();
  const double mhz = j["summary"]["clock"]["value"].get<double>();
  const std::set<std::string> derived = {"entry", "hw", "note", "volume_spec", "volume", "utilisation", "drain",
                                         "published_fps", "published_samples_per_s", "published_tag",
                                         "published_source", "fps_error", "samples_per_s_error"};
  const std::string doc = slurp(fs::path(VPSIM_TESTS_DIR) / ".." / "docs" / "hwmodel.md");
  size_t of_stats = 0;
  for (const std::string& h : header) {
    SCOPED_TRACE(h);
    EXPECT_NE(doc.find("`" + h + "`"), std::string::npos) << "not in docs/hwmodel.md's CSV columns";
    const std::string name = h.substr(0, h.find(" ["));
    const std::string unit = h.find(" [") == std::string::npos ? "" : h.substr(h.find(" [") + 2, h.size() - h.find(" [") - 3);
    if (name.find('.') == std::string::npos) {
      EXPECT_TRUE(derived.count(name) || j["summary"].contains(name) || j["frame"].contains(name) ||
                  j["host"].contains(name))
          << "neither a stat nor a documented name";
      continue;
    }
    ASSERT_TRUE(stats.count(name)) << "named like a stat, but stats.json has no such stat";
    ++of_stats;
    const auto& [value, stat_unit] = stats[name];
    double expected = value;
    if (unit == "%") expected = stat_unit == "cycles" ? value / cycles * 100 : value * 100;
    else if (unit == "GB/s" && stat_unit == "bytes/cycle") expected = value * mhz / 1e3;
    else EXPECT_EQ(unit, stat_unit);
    EXPECT_NEAR(std::stod(row.at(h)), expected, 1e-9 * std::abs(expected));
  }
  EXPECT_EQ(of_stats, 7u);
}

TEST_F(FpsCommand, SetFileOverridesVolumesAndPublishedFigures) {
  spit(dir_ / "set.toml", R"(description = "test set"
volume = "builtin:sphere?n=20"
entries = [
  { name = "a", hw = "vp500" },
  { name = "b", hw = "my-hw.toml", hw_overrides = ["pipelines=2"], scene = ["sampling.supersampling=2"] },
  { name = "c", hw = "vp500", volume = "builtin:sphere?dims=16x20x24" },
]
[[published]]
entry = "a"
dims = [16, 16, 16]
fps = 1.0
tag = "S"
source = "not this size"
[[published]]
entry = "a"
dims = [20, 20, 20]
fps = 1000.0
samples_per_s = 1e8
tag = "I"
source = "this one, with a comma"
[[published]]
entry = "c"
samples_per_s = 1e9
tag = "?"
source = "any size"
)");
  spit(dir_ / "my-hw.toml", "pipelines = 4\n[memory]\nideal = true\n");
  const Result r = vpsim("fps --set " + (dir_ / "set.toml").string() + " --format csv", dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = csv_rows(r.out);
  ASSERT_EQ(rows.size(), 3u) << r.out;
  EXPECT_EQ(rows[0].at("volume [voxels]"), "20x20x20");
  EXPECT_EQ(rows[0].at("published_source"), "this one, with a comma");
  EXPECT_EQ(rows[0].at("published_tag"), "I");
  EXPECT_NEAR(std::stod(rows[0].at("fps_error [%]")), (std::stod(rows[0].at("fps [frames/s]")) / 1000 - 1) * 100, 1e-6);
  EXPECT_EQ(rows[1].at("pipelines [pipelines]"), "2");  // the entry's override after the file's value
  EXPECT_EQ(rows[1].at("supersampling [x]"), "2");
  EXPECT_TRUE(rows[1].at("voxmem.peak_bandwidth [GB/s]").empty());  // ideal memory: no peak
  EXPECT_EQ(rows[2].at("volume [voxels]"), "16x20x24");
  EXPECT_EQ(rows[2].at("published_tag"), "?");
  EXPECT_TRUE(rows[2].at("fps_error [%]").empty());

  // A hardware preset on its own, and -H for every entry.
  const Result h = vpsim("fps --set " + (dir_ / "set.toml").string() + " --preset vp1000-class --preset a -H pipelines=1 --format csv",
                         dir_);
  ASSERT_EQ(h.code, 0) << h.err;
  const auto hr = csv_rows(h.out);
  ASSERT_EQ(hr.size(), 2u);
  EXPECT_EQ(hr[0].at("entry"), "vp1000-class");
  EXPECT_EQ(hr[0].at("clock [MHz]"), "140");
  EXPECT_EQ(hr[1].at("pipelines [pipelines]"), "1");
}

TEST_F(FpsCommand, BadInputsNameTheFlagFileOrKey) {
  const fs::path out = dir_ / "o";
  const auto fails = [&](const std::string& args, const std::vector<std::string>& named) {
    const Result r = vpsim("fps " + std::string(kVolume) + " " + args + " --out " + out.string(), dir_);
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
    for (const std::string& n : named) EXPECT_NE(r.err.find(n), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << args;  // nothing written on an error
  };
  fails("--preset no-such-entry", {"--preset no-such-entry", "vp500-ideal"});
  fails("--set no-such-set", {"--set no-such-set", "no-such-set.toml"});
  fails("--set " + (dir_ / "missing.toml").string(), {"missing.toml"});
  fails("--format xml", {"--format"});
  fails("-H pipelinez=4", {"pipelinez"});
  fails("-p view.widht=4", {"view.widht"});

  const auto bad_set = [&](const std::string& name, const std::string& text, const std::vector<std::string>& named) {
    const fs::path p = dir_ / (name + ".toml");
    spit(p, text);
    std::vector<std::string> all = named;
    all.push_back(p.string());
    fails("--set " + p.string(), all);
  };
  bad_set("unknown_key", "entries = [{ name = \"a\", hw = \"vp500\", hw_overide = [\"pipelines=8\"] }]\n",
          {"entries[0].hw_overide", "unknown key"});
  bad_set("no_hw", "entries = [{ name = \"a\" }]\n", {"entries[0].hw"});
  bad_set("no_entries", "volume = \"builtin:sphere?n=8\"\n", {"entries"});
  bad_set("twice", "entries = [{ name = \"a\", hw = \"vp500\" }, { name = \"a\", hw = \"vp500\" }]\n",
          {"entries[1].name", "\"a\""});
  bad_set("bad_name", "entries = [{ name = \"a/b\", hw = \"vp500\" }]\n", {"entries[0].name"});
  bad_set("bad_hw_key", "entries = [{ name = \"a\", hw = \"vp500\", hw_overrides = [\"pipelines=3\"] }]\n",
          {"entry \"a\"", "pipelines"});
  bad_set("bad_preset", "entries = [{ name = \"a\", hw = \"no-such-hw\" }]\n", {"entry \"a\"", "no-such-hw"});
  bad_set("bad_scene_key", "entries = [{ name = \"a\", hw = \"vp500\", scene = [\"sampling.supersampling=3\"] }]\n",
          {"entry \"a\"", "sampling.supersampling"});
  bad_set("not_kv", "entries = [{ name = \"a\", hw = \"vp500\", scene = [\"shading\"] }]\n", {"entries[0].scene[0]"});
  bad_set("published_entry",
          "entries = [{ name = \"a\", hw = \"vp500\" }]\n[[published]]\nentry = \"b\"\nfps = 1.0\ntag = \"S\"\nsource = \"x\"\n",
          {"published[0].entry", "\"b\""});
  bad_set("published_tag",
          "entries = [{ name = \"a\", hw = \"vp500\" }]\n[[published]]\nentry = \"a\"\nfps = 1.0\ntag = \"Q\"\nsource = \"x\"\n",
          {"published[0].tag"});
  bad_set("published_value",
          "entries = [{ name = \"a\", hw = \"vp500\" }]\n[[published]]\nentry = \"a\"\nfps = -1.0\ntag = \"S\"\nsource = \"x\"\n",
          {"published[0].fps"});
  bad_set("published_dims",
          "entries = [{ name = \"a\", hw = \"vp500\" }]\n[[published]]\nentry = \"a\"\ndims = [1, 2]\nfps = 1.0\ntag = \"S\"\nsource = \"x\"\n",
          {"published[0].dims"});
  bad_set("syntax", "entries = [{ name = \"a\", hw = \"vp500\" \n", {"syntax.toml:"});
}

TEST_F(FpsCommand, OutputsAppearWholeOrNotAtAll) {
  // The second entry's folder cannot be created (a file is in the way): the
  // files of the set written before it are removed again.
  const fs::path out = dir_ / "o";
  fs::create_directories(out);
  spit(out / "vp500-p8", "in the way\n");
  const Result r = vpsim(std::string("fps ") + kVolume + " --preset vp500 --preset vp500-p8 --out " + out.string(), dir_);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("vp500-p8"), std::string::npos) << r.err;
  for (const char* f : {"fps.txt", "fps.md", "fps.csv", "vp500/scene.toml", "vp500/hw.toml", "vp500/stats.json"})
    EXPECT_FALSE(fs::exists(out / f)) << f;
  for (const auto& p : fs::recursive_directory_iterator(out))
    EXPECT_EQ(p.path().filename().string().find(".tmp."), std::string::npos) << p.path();
  EXPECT_TRUE(r.out.empty()) << r.out;  // no table either
}

}  // namespace
