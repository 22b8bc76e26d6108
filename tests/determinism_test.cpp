// Determinism of `vpsim golden` end to end: identical runs, and runs that
// differ only in the thread count, give byte-identical images and identical
// resolved scenes and summaries apart from what measures the host (the
// summary's "host" object; the command line where it differs).
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "tests/command_util.h"

namespace {

namespace fs = std::filesystem;

using vpsim::test::slurp;

// Runs vpsim in `cwd` and returns its exit status (-1 when killed by a
// signal); stderr goes to cwd/stderr.txt.
int run_vpsim(const fs::path& cwd, std::vector<std::string> args) {
  return vpsim::test::vpsim_exec(cwd, std::move(args)).code;
}

// "" when equal, else where the bytes first differ.
std::string byte_difference(const std::string& a, const std::string& b) {
  if (a == b) return "";
  size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
  return "sizes " + std::to_string(a.size()) + " and " + std::to_string(b.size()) + ", first difference at byte " +
         std::to_string(i);
}

// The resolved scene without its comment lines (they quote the command).
std::string without_comments(const std::string& toml) {
  std::istringstream in(toml);
  std::string out;
  for (std::string line; std::getline(in, line);)
    if (line.rfind("#", 0) != 0) out += line + "\n";
  return out;
}

struct SceneCase {
  const char* name;
  std::vector<std::string> params;  // -p overrides of the default scene
};

// gtest prints the parameter in test names and failures: its name, not bytes.
void PrintTo(const SceneCase& c, std::ostream* os) { *os << c.name; }

// The default scene (Marschner-Lobb 64^3, 12 bits, 512^2) and variants of it.
const SceneCase kScenes[] = {
    {"Default", {}},
    {"Mip", {"compositing.mode=mip"}},
    {"Preintegrated", {"classification.order=preintegrated"}},
    {"Crop", {"crop.enabled=true", "crop.preset=cross", "crop.x=[16,48]", "crop.y=[16,48]", "crop.z=[8,56]"}},
    {"Clip", {"clip.0.normal=[1,1,0]", "clip.0.distance=-4", "clip.0.falloff=3",
              "clip.1.normal=[0,0,-1]", "clip.1.distance=-20", "clip.1.thickness=30", "clip.1.keep=outside"}},
    {"Supersampling2", {"sampling.supersampling=2"}},
};

class Determinism : public ::testing::TestWithParam<SceneCase> {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vpsim_det_" + std::to_string(getpid()) + "_" + GetParam().name);
    fs::remove_all(dir_);
    for (const char* d : {"a", "b", "c"}) fs::create_directories(dir_ / d);
  }
  void TearDown() override {
    if (HasFailure())
      std::cerr << "files kept in " << dir_ << "\n";
    else
      fs::remove_all(dir_);
  }

  // The same command line in a, b (1 thread) and c (2 threads); the output
  // directory is relative so that the recorded commands of a and b agree.
  void render_all() {
    for (const char* d : {"a", "b", "c"}) {
      std::vector<std::string> args = {"golden", "--threads", d[0] == 'c' ? "2" : "1", "--out", "out"};
      for (const std::string& p : GetParam().params) args.insert(args.end(), {"-p", p});
      ASSERT_EQ(run_vpsim(dir_ / d, args), 0) << d << ": " << slurp(dir_ / d / "stderr.txt");
    }
  }
  std::string file(const char* run, const char* name) const { return slurp(dir_ / run / "out" / name); }

  fs::path dir_;
};

TEST_P(Determinism, SameBytesForSameRunsAndAnyThreadCount) {
  ASSERT_NO_FATAL_FAILURE(render_all());

  for (const char* name : {"base_plane.exr", "image.exr", "image.png"}) {
    const std::string a = file("a", name);
    ASSERT_FALSE(a.empty()) << name;
    EXPECT_EQ(byte_difference(a, file("b", name)), "") << name << ": two identical runs";
    EXPECT_EQ(byte_difference(a, file("c", name)), "") << name << ": 1 thread vs 2 threads";
  }

  const std::string scene_a = file("a", "scene.toml");
  EXPECT_EQ(byte_difference(scene_a, file("b", "scene.toml")), "") << "scene.toml: two identical runs";
  EXPECT_EQ(without_comments(scene_a), without_comments(file("c", "scene.toml"))) << "scene.toml: 1 vs 2 threads";

  // Summaries: equal once the "host" object is left out (and the command
  // line, where the thread count on it differs).
  auto summary = [&](const char* run) { return nlohmann::ordered_json::parse(file(run, "summary.json")); };
  nlohmann::ordered_json a = summary("a"), b = summary("b"), c = summary("c");
  for (const char* key : {"date_utc", "wall_s", "samples_per_s", "threads", "hostname"})
    EXPECT_TRUE(a["host"].contains(key)) << "host." << key << " missing";
  EXPECT_EQ(a["host"]["threads"], 1);
  EXPECT_EQ(c["host"]["threads"], 2);
  for (auto* j : {&a, &b, &c}) j->erase("host");
  EXPECT_EQ(a, b) << "summary.json of two identical runs, without \"host\":\n" << a.dump(2) << "\n" << b.dump(2);
  EXPECT_NE(a["command"], c["command"]);
  a.erase("command");
  c.erase("command");
  EXPECT_EQ(a, c) << "summary.json, 1 vs 2 threads, without \"host\" and \"command\":\n"
                  << a.dump(2) << "\n" << c.dump(2);
  // Nothing host-dependent is left outside "host": every stat is a count.
  for (auto& [key, value] : a["stats"].items()) EXPECT_TRUE(value.is_number_unsigned()) << "stats." << key;
}

INSTANTIATE_TEST_SUITE_P(Scenes, Determinism, ::testing::ValuesIn(kScenes),
                         [](const ::testing::TestParamInfo<SceneCase>& info) { return info.param.name; });

}  // namespace
