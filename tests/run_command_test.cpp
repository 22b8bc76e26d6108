// `vpsim run` end to end: files, the check, stats with units, config errors.
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/command_util.h"

namespace {

namespace fs = std::filesystem;

using Result = vpsim::test::CommandResult;

using vpsim::test::slurp;

Result vpsim(const std::string& args, const fs::path& dir) { return vpsim::test::vpsim_command(args, dir); }

class RunCommand : public vpsim::test::ScratchDirTest {};

constexpr const char* kTiny = "--volume 'builtin:marschner-lobb?dims=20x17x15&bits=12' -p view.width=48 -p view.height=48";

TEST_F(RunCommand, WritesEverythingAndChecksBitExact) {
  const fs::path out = dir_ / "o";
  const Result r = vpsim(std::string("run ") + kTiny + " --check --out " + out.string(), dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("check: bit-exact"), std::string::npos) << r.out;
  for (const char* f : {"base_plane.exr", "image.exr", "image.png", "scene.toml", "hw.toml", "stats.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto j = nlohmann::json::parse(slurp(out / "stats.json"));
  EXPECT_EQ(j["check"], "bit-exact");
  EXPECT_GT(j["summary"]["cycles"]["value"].get<double>(), 0);
  EXPECT_EQ(j["summary"]["fps"]["unit"], "frames/s");
  EXPECT_GT(j["host"]["simulated_cycles_per_s"].get<double>(), 0);
  for (const auto& s : j["stats"]) EXPECT_FALSE(s["unit"].get<std::string>().empty()) << s["name"];
  // The resolved hardware file runs the same frame again: same cycles.
  const fs::path again = dir_ / "again";
  const Result r2 = vpsim(std::string("run ") + kTiny + " --hw " + (out / "hw.toml").string() + " --out " +
                              again.string(),
                          dir_);
  ASSERT_EQ(r2.code, 0) << r2.err;
  const auto j2 = nlohmann::json::parse(slurp(again / "stats.json"));
  EXPECT_EQ(j2["summary"]["cycles"]["value"], j["summary"]["cycles"]["value"]);
}

TEST_F(RunCommand, HardwareOverridesChangeCyclesNotPixels) {
  const Result a = vpsim(std::string("run ") + kTiny + " -H pipelines=8 --check --out " + (dir_ / "a").string(), dir_);
  ASSERT_EQ(a.code, 0) << a.err;
  const Result b = vpsim(std::string("run ") + kTiny + " -H pipelines=2 -H stall_rate=0.1 --check --out " +
                             (dir_ / "b").string(),
                         dir_);
  ASSERT_EQ(b.code, 0) << b.err;
  const double ca = nlohmann::json::parse(slurp(dir_ / "a" / "stats.json"))["summary"]["cycles"]["value"];
  const double cb = nlohmann::json::parse(slurp(dir_ / "b" / "stats.json"))["summary"]["cycles"]["value"];
  EXPECT_GT(cb, 2 * ca);
}

TEST_F(RunCommand, BadHardwareConfigsNameTheKey) {
  const fs::path out = dir_ / "o";
  Result r = vpsim(std::string("run ") + kTiny + " -H pipelinez=4 --out " + out.string(), dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("pipelinez"), std::string::npos) << r.err;
  r = vpsim(std::string("run ") + kTiny + " -H memory.t_cl=abc --out " + out.string(), dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("memory.t_cl"), std::string::npos) << r.err;
  r = vpsim(std::string("run ") + kTiny + " -H pipelines=3 --out " + out.string(), dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("pipelines"), std::string::npos) << r.err;
  r = vpsim(std::string("run ") + kTiny + " --hw no-such-preset --out " + out.string(), dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no-such-preset"), std::string::npos) << r.err;
  r = vpsim(std::string("run ") + kTiny + " -p sampling.gradient=\\\"voxel-interpolated\\\" --out " + out.string(), dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("sampling.gradient"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));  // nothing written on an error
}

}  // namespace
