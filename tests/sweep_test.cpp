// The sweep file (tools/sweep/sweep_file.h): its axes and their expansion
// into points, stable ids, refused points, and the one-line errors of bad input.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "golden/input/errors.h"
#include "tests/fuzz/harness_sweep.h"
#include "tools/sweep/sweep_file.h"

namespace {

using namespace vpsim::sweep;

SweepFile parse(const std::string& text) { return parse_sweep(text, "/tmp/s.toml"); }

// The InputError parse_sweep throws for `text` ("" if none).
std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const vpsim::InputError& e) {
    return e.what();
  }
  return "";
}

std::vector<std::string> texts(const AxisKey& k) {
  std::vector<std::string> v;
  for (const Value& x : k.values) v.push_back(x.toml);
  return v;
}

const char* kTwoAxes = R"(
volume = "builtin:sphere?n=16"
[[axis]]
hw = "pipelines"
values = [1, 2, 4]
[[axis]]
scene = "view.azimuth"
values = [0.0, 30.0]
)";

TEST(SweepFile, ProductOfAxesLastFastest) {
  const SweepFile s = parse(kTwoAxes);
  EXPECT_EQ(s.points, 6u);
  EXPECT_EQ(s.columns, (std::vector<std::string>{"pipelines", "view.azimuth"}));
  const Point p = point_at(s, 3);  // pipelines index 1, azimuth index 1
  EXPECT_EQ(p.hw_overrides, std::vector<std::string>{"pipelines=2"});
  EXPECT_EQ(p.scene_overrides, std::vector<std::string>{"view.azimuth=30.0"});
  EXPECT_EQ(p.volume, "builtin:sphere?n=16");
  ASSERT_EQ(p.values.size(), 2u);
  EXPECT_EQ(p.values[0]->plain, "2");
  EXPECT_EQ(point_at(s, 4).hw_overrides, std::vector<std::string>{"pipelines=4"});
  EXPECT_EQ(point_at(s, 4).scene_overrides, std::vector<std::string>{"view.azimuth=0.0"});
}

TEST(SweepFile, Ranges) {
  const SweepFile s = parse(R"(
scene_overrides = ["view.width=32"]
[[axis]]
hw = "memory.modules"
from = 1
to = 7
step = 3
[[axis]]
scene = "view.elevation"
from = 0.0
to = 1.0
step = 0.1
[[axis]]
scene = "view.azimuth"
from = 90
to = 0.0
step = -45
)");
  EXPECT_EQ(texts(s.axes[0].keys[0]), (std::vector<std::string>{"1", "4", "7"}));
  const std::vector<std::string> tenths = texts(s.axes[1].keys[0]);
  ASSERT_EQ(tenths.size(), 11u);  // 1.0 included though 10 steps of 0.1 overshoot it by an ulp
  EXPECT_EQ(tenths[3], "0.30000000000000004");  // from + 3 * step, no accumulated sum
  EXPECT_EQ(tenths[10], "1.0");
  EXPECT_EQ(texts(s.axes[2].keys[0]), (std::vector<std::string>{"90.0", "45.0", "0.0"}));
  EXPECT_EQ(s.points, 3u * 11u * 3u);
  EXPECT_EQ(point_at(s, 0).scene_overrides.front(), "view.width=32");  // fixed first, then swept
}

TEST(SweepFile, ZippedKeysMoveTogetherAndVolumesAreAnAxis) {
  const SweepFile s = parse(R"(
volume = ["builtin:sphere?n=16", "builtin:sphere?n=8"]
[[axis]]
[[axis.zip]]
hw = "pipelines"
values = [2, 4]
[[axis.zip]]
hw = "memory.modules"
values = [2, 4]
)");
  EXPECT_EQ(s.points, 4u);
  EXPECT_EQ(s.columns, (std::vector<std::string>{"volume", "pipelines", "memory.modules"}));
  const Point p = point_at(s, 3);
  EXPECT_EQ(p.volume, "builtin:sphere?n=8");
  EXPECT_EQ(p.hw_overrides, (std::vector<std::string>{"pipelines=4", "memory.modules=4"}));
}

TEST(SweepFile, StableIdsAndRefusedPoints) {
  const SweepFile a = parse(kTwoAxes), b = parse(kTwoAxes);
  std::set<std::string> ids;
  for (size_t i = 0; i < a.points; ++i) {
    const Resolved r = resolve(a, i);
    ASSERT_FALSE(r.refused) << *r.refused;
    EXPECT_EQ(r.id.size(), 12u);
    EXPECT_EQ(r.id.find_first_not_of("0123456789abcdef"), std::string::npos);
    EXPECT_EQ(r.id, resolve(b, i).id);  // the same file gives the same ids
    EXPECT_EQ(r.config.pipelines, a.axes[0].keys[0].values[i / 2].toml[0] - '0');
    ids.insert(r.id);
  }
  EXPECT_EQ(ids.size(), a.points);
  // The id is the resolved run's, not the text's: 30 and 30.0 are one point.
  const SweepFile c = parse(R"(
volume = "builtin:sphere?n=16"
[[axis]]
scene = "view.azimuth"
values = [30, 30.0]
)");
  EXPECT_EQ(resolve(c, 0).id, resolve(c, 1).id);

  const SweepFile r = parse(R"(
volume = "builtin:sphere?n=16"
[[axis]]
hw = "pipelines"
values = [2, 3, 4]
)");
  const Resolved bad = resolve(r, 1);
  ASSERT_TRUE(bad.refused);
  EXPECT_NE(bad.refused->find("pipelines"), std::string::npos) << *bad.refused;
  EXPECT_EQ(bad.refused->find('\n'), std::string::npos);
  EXPECT_FALSE(resolve(r, 0).refused);
  EXPECT_FALSE(resolve(r, 2).refused);
  EXPECT_EQ(bad.id, resolve(r, 1).id);
  EXPECT_NE(bad.id, resolve(r, 0).id);
}

TEST(SweepFile, BadInputIsOneLineNamingFileAndKey) {
  const struct {
    const char* text;
    const char* expect;
  } cases[] = {
      {"volume = [", "/tmp/s.toml:1:"},
      {"hw = \"vp500\"\ndescriptoin = \"x\"", "descriptoin: unknown key; did you mean description?"},
      {"[[axis]]\nhw = \"pipelines\"\nvalues = []", "axis[0].values: empty axis"},
      {"[[axis]]\nhw = \"pipelines\"\nfrom = 1\nto = 4\nstep = 0", "axis[0].step: must not be 0"},
      {"[[axis]]\nscene = \"view.azimuth\"\nfrom = 0.0\nto = 4.0\nstep = -1.0", "axis[0].step: goes away"},
      {"[[axis]]\nhw = \"pipelines\"\nfrom = 1\nto = 4", "axis[0].step: missing"},
      {"[[axis]]\nhw = \"pipelines\"\nvalues = [1]\nfrom = 1", "give values or from/to/step"},
      {"[[axis]]\nhw = \"pipelines\"\nfrom = 1\nto = 4\nstep = \"1\"", "axis[0].step: expected a finite number"},
      {"[[axis]]\nscene = \"view.azimut\"\nvalues = [1.0]", "unknown key; did you mean view.azimuth?"},
      {"[[axis]]\nhw = \"pipeline\"\nvalues = [1]", "hw key \"pipeline\": unknown key; did you mean pipelines?"},
      {"[[axis]]\nhw = \"pipelines\"\nscene = \"view.azimuth\"\nvalues = [1]", "one of them"},
      {"[[axis]]\nhw = \"pipelines\"\nvalues = [{a = 1}]", "axis[0].values[0]: expected a number"},
      {"[[axis]]\nhw = \"pipelines\"\nvalues = [1]\n[[axis]]\nhw = \"pipelines\"\nvalues = [2]", "swept twice"},
      {"[[axis]]\nhw = \"pipelines\"\nfrom = 1\nto = 20000\nstep = 1", "more than the 10000 points"},
      {"[[axis]]\nhw = \"pipelines\"\nfrom = 1\nto = 200\nstep = 1\n[[axis]]\nscene = \"view.azimuth\"\n"
       "from = 1\nto = 200\nstep = 1",
       "more than the 10000 points"},
      {"[[axis]]\n[[axis.zip]]\nhw = \"pipelines\"\nvalues = [1, 2]\n[[axis.zip]]\nhw = \"memory.modules\"\n"
       "values = [1]",
       "axis[0].zip[1]: has 1 values"},
      {"hw_overrides = [\"pipelines\"]", "hw_overrides[0]: expected key=value"},
      {"hw_overrides = [\"pipelines=3\"]", "the base scene and hardware"},
      {"volume = []", "volume: empty axis"},
      {"[[axis]]\nhw = \"pipelines\"\nvalue = [1]", "axis[0].value: unknown key; did you mean axis[0].values?"},
      {"[[axis]]\nhw = \"pipelines\"\nvalues = [2]\n[[axis]]\nhw = \"pipelines\"\nstep = 0\nform = 1",
       "axis[1].form: unknown key"},
      {"hw = \"nosuchpreset\"", "the base scene and hardware"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of(c.text);
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.text << "\n  got: " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    EXPECT_EQ(e.rfind("/tmp/s.toml", 0), 0u) << e;
  }
}

TEST(SweepFile, ShortHashIsFnv1a) {
  EXPECT_EQ(short_hash(""), "cbf29ce48422");  // FNV-1a 64 offset basis 0xcbf29ce484222325
  EXPECT_EQ(short_hash("a"), "af63dc4c8601");  // 0xaf63dc4c8601ec8c
}

// Every sweep file of the docs reads, and its first point resolves.
TEST(SweepFile, DocsSweepsRead) {
  namespace fs = std::filesystem;
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(VPSIM_TESTS_DIR).parent_path() / "docs" / "sweeps")) {
    const SweepFile s = load_sweep(e.path().string());
    EXPECT_FALSE(resolve(s, 0).refused) << e.path();
    ++n;
  }
  EXPECT_GE(n, 3u);
}

// The seeds of the fuzz harness through its body (tests/fuzz/harness_sweep.h):
// each accepted, and what an accepted sweep must hold, held.
TEST(SweepFile, FuzzSeedsReplay) {
  namespace fs = std::filesystem;
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(VPSIM_TESTS_DIR) / "fuzz" / "corpus" / "fuzz_sweep")) {
    std::ifstream in(e.path(), std::ios::binary);
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    EXPECT_NO_THROW(parse_sweep(text, "/fuzz/sweep.toml")) << e.path();
    EXPECT_NO_THROW(vpsim::fuzz::sweep_file(reinterpret_cast<const uint8_t*>(text.data()), text.size())) << e.path();
    ++n;
  }
  EXPECT_GE(n, 3u);
}

// [objectives]: the table's Pareto front (tools/sweep/pareto.h).
// kTwoAxes, an axis of strings, and an [objectives] table of `lines`.
std::string with_objectives(const char* lines = nullptr) {
  std::string s = kTwoAxes;
  s.append("[[axis]]\nhw = \"memory.layout\"\nvalues = [\"linear\", \"blocked\"]\n");
  if (lines) s.append("[objectives]\n").append(lines);
  return s;
}

TEST(ParetoObjectives, ReadFromTheSweepFile) {
  const SweepFile s = parse(with_objectives("maximise = [\"fps\"]\nminimise = [\"onchip_sram\", \"pipelines\"]\n"));
  EXPECT_EQ(s.objectives.maximise, std::vector<std::string>{"fps"});
  EXPECT_EQ(s.objectives.minimise, (std::vector<std::string>{"onchip_sram", "pipelines"}));
  EXPECT_TRUE(parse(with_objectives()).objectives.empty());
}

TEST(ParetoObjectives, UnknownOrRepeatedColumnsAreOneLineErrorsNamingTheKey) {
  EXPECT_EQ(error_of(with_objectives("maximise = [\"fsp\"]\n")),
            "/tmp/s.toml: objectives.maximise[0]: unknown column \"fsp\" (a numeric column of results.csv, without "
            "its unit); did you mean fps?");
  // A swept key of strings and the volume's dims are no numbers.
  EXPECT_NE(error_of(with_objectives("minimise = [\"fps\", \"memory.layout\"]\n")).find("objectives.minimise[1]: unknown column"),
            std::string::npos);
  EXPECT_NE(error_of(with_objectives("minimise = [\"volume\"]\n")).find("unknown column"), std::string::npos);
  EXPECT_NE(error_of(with_objectives("minimise = [\"fps [frames/s]\"]\n")).find("unknown column"), std::string::npos);
  EXPECT_EQ(error_of(with_objectives("maximise = [\"fps\"]\nminimise = [\"fps\"]\n")),
            "/tmp/s.toml: objectives.minimise[0]: \"fps\" is an objective twice");
  EXPECT_NE(error_of(with_objectives("maximize = [\"fps\"]\n")).find("objectives.maximize"), std::string::npos);
  EXPECT_NE(error_of(with_objectives("maximise = \"fps\"\n")).find("objectives.maximise"), std::string::npos);
}

}  // namespace
