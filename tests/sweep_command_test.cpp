// `vpsim sweep` end to end, on 16^3 volumes: one row per point, refused
// points recorded, the same cycles as `vpsim run`, resuming, a crashed or
// failing point recorded while the others go on, a stop by SIGTERM or SIGINT
// that keeps what finished, shards and single points merged into the table of
// one run, and bad input refused with nothing written.
#include <signal.h>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/command_util.h"

namespace {

namespace fs = std::filesystem;
using vpsim::test::slurp;
using Result = vpsim::test::CommandResult;

class SweepCommand : public vpsim::test::ScratchDirTest {
 protected:
  Result vpsim(const std::string& args) { return vpsim::test::vpsim_command(args, dir_); }
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }
  size_t point_files(const fs::path& out) {
    size_t n = 0;
    for (const auto& e : fs::directory_iterator(out / "points")) n += e.path().extension() == ".json";
    return n;
  }
};

// 4 x 3 = 12 points, those with pipelines = 3 refused.
const char* kSweep = R"(
volume = "builtin:sphere?n=16"
scene_overrides = ["view.width=24", "view.height=24"]
[[axis]]
hw = "pipelines"
values = [1, 2, 3, 4]
[[axis]]
scene = "view.azimuth"
from = 0.0
to = 60.0
step = 30.0
)";

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream s(text);
  for (std::string l; std::getline(s, l);) out.push_back(l);
  return out;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out(1);
  for (char c : line) {
    if (c == ',') out.emplace_back();
    else out.back().push_back(c);
  }
  return out;
}

// Column `name` of every row of a CSV without quoted commas.
std::vector<std::string> column(const std::string& csv, const std::string& name) {
  const auto rows = lines(csv);
  const auto head = split(rows.at(0));
  const size_t c = size_t(std::find(head.begin(), head.end(), name) - head.begin());
  EXPECT_LT(c, head.size()) << name;
  std::vector<std::string> out;
  for (size_t r = 1; r < rows.size() && c < head.size(); ++r) out.push_back(split(rows[r]).at(c));
  return out;
}

// The table without the host-measured column.
std::string without_wall_time(const std::string& csv) {
  std::string out;
  const auto rows = lines(csv);
  const auto head = split(rows.at(0));
  const size_t c = size_t(std::find(head.begin(), head.end(), "wall_s [s]") - head.begin());
  for (const std::string& r : rows) {
    auto f = split(r);
    if (c < f.size()) f.erase(f.begin() + long(c));
    for (size_t i = 0; i < f.size(); ++i) out += (i ? "," : "") + f[i];
    out += "\n";
  }
  return out;
}

TEST_F(SweepCommand, OneRowPerPointRefusedRecordedCyclesAsVpsimRun) {
  const std::string file = write("s.toml", kSweep);
  const Result r = vpsim("sweep " + file + " --jobs 2 --out " + (dir_ / "out").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("12 points (12 run, 0 done before; 3 refused, 0 failed)"), std::string::npos) << r.out;
  const std::string csv = slurp(dir_ / "out" / "results.csv");
  EXPECT_EQ(lines(csv).size(), 13u);
  EXPECT_EQ(lines(slurp(dir_ / "out" / "results.jsonl")).size(), 12u);
  EXPECT_EQ(point_files(dir_ / "out"), 12u);
  const auto status = column(csv, "status"), pipes = column(csv, "pipelines");
  for (size_t i = 0; i < status.size(); ++i) EXPECT_EQ(status[i], pipes[i] == "3" ? "refused" : "ok") << i;
  // The JSON lines: keyed as the CSV's header, the error of a refused point.
  const auto rows = lines(slurp(dir_ / "out" / "results.jsonl"));
  const auto row6 = nlohmann::json::parse(rows.at(6));
  EXPECT_EQ(row6["index"], 6);
  EXPECT_EQ(row6["pipelines"], 3);
  EXPECT_EQ(row6["status"], "refused");
  EXPECT_NE(row6["error"].get<std::string>().find("pipelines: must be 1, 2, 4, 8 or 16, got 3"), std::string::npos);
  EXPECT_TRUE(row6["cycles [cycles]"].is_null());
  EXPECT_EQ(nlohmann::json::parse(rows.at(4))["cycles [cycles]"].dump(), column(csv, "cycles [cycles]").at(4));
  // Point 4 (pipelines = 2, azimuth 30) against the same run by `vpsim run`.
  const Result run = vpsim("run --volume 'builtin:sphere?n=16' -p view.width=24 -p view.height=24 -p view.azimuth=30 "
                           "-H pipelines=2 --out " + (dir_ / "run").string());
  ASSERT_EQ(run.code, 0) << run.err;
  const auto stats = nlohmann::json::parse(slurp(dir_ / "run" / "stats.json"));
  EXPECT_EQ(column(csv, "index").at(4), "4");
  EXPECT_EQ(column(csv, "view.azimuth").at(4), "30.0");
  EXPECT_EQ(column(csv, "cycles [cycles]").at(4), std::to_string(uint64_t(stats["summary"]["cycles"]["value"])));
  EXPECT_EQ(column(csv, "onchip_sram [bits]").at(4),
            std::to_string(uint64_t(stats["summary"]["onchip_sram"]["value"])));

  // Again: nothing runs, the same table.
  const Result again = vpsim("sweep " + file + " --out " + (dir_ / "out").string());
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.out.find("(0 run, 12 done before"), std::string::npos) << again.out;
  EXPECT_EQ(slurp(dir_ / "out" / "results.csv"), csv);
}

TEST_F(SweepCommand, ACrashOrAnInternalErrorIsRecordedAndTheSweepGoesOn) {
  const std::string file = write("s.toml", kSweep);
  const std::string out = (dir_ / "out").string();
  ASSERT_EQ(vpsim("sweep " + file + " --list --out " + out).code, 0);
  // The id of point 0 from --list (one command per distinct point).
  const auto listed = lines(slurp(dir_ / "out.txt"));
  ASSERT_EQ(listed.size(), 12u);
  const size_t at = listed[0].find("--only ");
  ASSERT_NE(at, std::string::npos) << listed[0];
  const std::string first = listed[0].substr(at + 7, 12);
  for (const char* fault : {"abort", "internal"}) {
    setenv("VPSIM_SWEEP_FAULT", (first + ":" + fault).c_str(), 1);
    const Result r = vpsim("sweep " + file + " --jobs 2 --out " + out + "-" + fault);
    unsetenv("VPSIM_SWEEP_FAULT");
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string csv = slurp(out + "-" + std::string(fault) + "/results.csv");
    const auto status = column(csv, "status"), err = column(csv, "error");
    ASSERT_EQ(status.size(), 12u);
    EXPECT_EQ(status[0], "failed");
    EXPECT_NE(err[0].find(fault[0] == 'a' ? "worker killed by signal 6" : "internal error: injected"), std::string::npos)
        << err[0];
    EXPECT_EQ(std::count(status.begin(), status.end(), "ok"), 8);
    // The same command again runs the failed point again (and only it).
    const Result again = vpsim("sweep " + file + " --out " + out + "-" + fault);
    EXPECT_NE(again.out.find("(1 run, 11 done before"), std::string::npos) << again.out;
    EXPECT_EQ(column(slurp(out + "-" + std::string(fault) + "/results.csv"), "status")[0], "ok");
  }
}

class SweepStop : public SweepCommand, public ::testing::WithParamInterface<int> {};

TEST_P(SweepStop, TheSignalStopsTheWorkersAndKeepsWhatFinished) {
  const std::string file = write("s.toml", kSweep);
  const std::string out = (dir_ / "out").string();
  ASSERT_EQ(vpsim("sweep " + file + " --list --out " + out).code, 0);
  const std::string last = lines(slurp(dir_ / "out.txt")).back();
  const std::string id = last.substr(last.find("--only ") + 7, 12);
  setenv("VPSIM_SWEEP_FAULT", (id + ":hang").c_str(), 1);
  const pid_t pid = vpsim::test::spawn_vpsim({"sweep", file, "--jobs", "2", "--out", out}, dir_.string(),
                                             (dir_ / "o.txt").string(), (dir_ / "e.txt").string());
  unsetenv("VPSIM_SWEEP_FAULT");
  // Every other point finishes; the hanging one never does.
  for (int i = 0; i < 400 && !(fs::exists(out + "/points") && point_files(out) == 11); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  ASSERT_EQ(point_files(out), 11u);
  kill(pid, GetParam());
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 128 + GetParam()) << slurp(dir_ / "e.txt");
  EXPECT_FALSE(fs::exists(out + "/results.csv"));
  for (const auto& e : fs::directory_iterator(out + "/points"))
    EXPECT_EQ(e.path().extension(), ".json") << e.path();  // no temporary left
  EXPECT_EQ(point_files(out), 11u);
  const Result resumed = vpsim("sweep " + file + " --out " + out);
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("(1 run, 11 done before"), std::string::npos) << resumed.out;
}

INSTANTIATE_TEST_SUITE_P(Signals, SweepStop, ::testing::Values(SIGTERM, SIGINT),
                         [](const auto& info) { return std::string(info.param == SIGINT ? "Sigint" : "Sigterm"); });

TEST_F(SweepCommand, ShardsAndSinglePointsMergeIntoTheTableOfOneRun) {
  const std::string file = write("s.toml", kSweep);
  const std::string d = dir_.string();
  ASSERT_EQ(vpsim("sweep " + file + " --out " + d + "/all").code, 0);
  for (int k = 1; k <= 3; ++k)
    ASSERT_EQ(vpsim("sweep " + file + " --jobs 1 --shard " + std::to_string(k) + "/3 --out " + d + "/s" + std::to_string(k)).code, 0);
  EXPECT_EQ(lines(slurp(dir_ / "s2" / "results.csv")).size(), 5u);  // points 1, 4, 7, 10
  EXPECT_EQ(column(slurp(dir_ / "s2" / "results.csv"), "index"), (std::vector<std::string>{"1", "4", "7", "10"}));
  const Result m = vpsim("sweep merge " + d + "/s1 " + d + "/s2 " + d + "/s3 --out " + d + "/merged");
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_NE(m.out.find("12 points from 3 folders, 0 missing"), std::string::npos) << m.out;
  const std::string all = slurp(dir_ / "all" / "results.csv");
  EXPECT_EQ(without_wall_time(slurp(dir_ / "merged" / "results.csv")), without_wall_time(all));
  EXPECT_NE(without_wall_time(all), without_wall_time(slurp(dir_ / "s1" / "results.csv")));

  // Ids do not depend on how the sweep file is named (its volume file is
  // named relative to it): by a relative name from its folder, or absolute.
  write("v_8x8x8_uint8.raw", std::string(512, '\x40'));
  const std::string vf = write("v.toml", "volume = \"v_8x8x8_uint8.raw\"\n[[axis]]\nhw = \"pipelines\"\nvalues = [2, 4]\n");
  const std::string abs = vpsim("sweep " + vf + " --list --out " + d + "/rel").out;
  ASSERT_EQ(std::system(("cd " + d + " && " + VPSIM_BINARY + " sweep v.toml --list --out rel > rel.txt").c_str()), 0);
  EXPECT_EQ(slurp(dir_ / "rel.txt"), abs);
  ASSERT_EQ(lines(abs).size(), 2u);
  ASSERT_EQ(std::system((lines(abs)[0] + " > /dev/null 2>&1").c_str()), 0);  // from another folder

  // --list: one command per point, each run on its own, merged.
  ASSERT_EQ(vpsim("sweep " + file + " --list --out " + d + "/one").code, 0);
  const auto commands = lines(slurp(dir_ / "out.txt"));
  ASSERT_EQ(commands.size(), 12u);
  std::string script;
  for (const std::string& c : commands) script += c + " > /dev/null 2>&1 && ";
  ASSERT_EQ(std::system((script + "true").c_str()), 0);
  const Result m2 = vpsim("sweep merge " + d + "/one/point-* --out " + d + "/merged2");
  ASSERT_EQ(m2.code, 0) << m2.err;
  EXPECT_EQ(without_wall_time(slurp(dir_ / "merged2" / "results.csv")), without_wall_time(all));
  // A shard alone, merged: the others' rows say "missing".
  ASSERT_EQ(vpsim("sweep merge " + d + "/s1 --out " + d + "/part").code, 0);
  const auto st = column(slurp(dir_ / "part" / "results.csv"), "status");
  EXPECT_EQ(std::count(st.begin(), st.end(), "missing"), 8);
  // A single point's folder holds its own point of the plan, not all of them.
  const fs::path one = fs::directory_iterator(fs::path(d) / "one")->path();
  EXPECT_EQ(nlohmann::json::parse(slurp(one / "sweep.json"))["points"].size(), 1u) << one;
  // Folders of another sweep are not merged.
  const std::string other = write("o.toml", "hw_overrides = [\"link_fifo_depth=8\"]\n" + std::string(kSweep));
  ASSERT_EQ(vpsim("sweep " + other + " --shard 2/3 --out " + d + "/o2").code, 0);
  const Result bad = vpsim("sweep merge " + d + "/s1 " + d + "/o2 --out " + d + "/bad");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("o2: holds another sweep than"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir_ / "bad"));
}

TEST_F(SweepCommand, BadInputExits2AndWritesNothing) {
  const std::string good = write("s.toml", kSweep);
  write("file", "x");
  const struct {
    std::string args, expect;
  } cases[] = {
      {"sweep " + write("u.toml", "volum = \"builtin:sphere?n=16\""), "volum: unknown key; did you mean volume?"},
      {"sweep " + write("e.toml", "[[axis]]\nhw = \"pipelines\"\nvalues = []"), "empty axis"},
      {"sweep " + write("z.toml", "[[axis]]\nhw = \"pipelines\"\nfrom = 1\nto = 2\nstep = 0"), "must not be 0"},
      {"sweep " + write("m.toml", "[[axis]\n"), "m.toml:1:"},
      {"sweep " + good + " --shard 4/3", "--shard 4/3: expected K/N"},
      {"sweep " + good + " --shard 0/3", "--shard 0/3: expected K/N"},
      {"sweep " + good + " --only 000000000000", "--only 000000000000: no point"},
  };
  for (const auto& c : cases) {
    const Result r = vpsim(c.args + " --out " + (dir_ / "out").string());
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_NE(r.err.find("vpsim: error: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "out")) << c.args;
  }
  const Result f = vpsim("sweep " + good + " --out " + (dir_ / "file").string());
  EXPECT_EQ(f.code, 2);
  EXPECT_EQ(slurp(dir_ / "file"), "x");
}

}  // namespace
