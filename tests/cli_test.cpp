// The vpsim command end to end: runs the binary (VPSIM_BINARY) in a temporary
// directory and checks its files, output and exit codes.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/command_util.h"
#include "traces/images/image_io.h"

namespace {

namespace fs = std::filesystem;

struct Outcome {
  bool exited = false;  // false: killed by a signal
  int code = -1;        // exit status when exited
  std::string out, err;
};

using vpsim::test::slurp;

int count_lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

const std::vector<std::string> kTiny = {"--volume", "builtin:sphere?n=16", "-p", "view.width=64",
                                        "-p",       "view.height=64"};

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("vpsim_cli_" + std::to_string(getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "logs");
  }
  void TearDown() override {
    if (HasFailure())
      std::cerr << "files kept in " << dir_ << "\n";
    else
      fs::remove_all(dir_);
  }

  // Starts vpsim with `args` in dir_, stdout and stderr to files.
  pid_t start(const std::vector<std::string>& args) {
    ++runs_;
    return vpsim::test::spawn_vpsim(args, dir_.string(), (dir_ / "logs" / (std::to_string(runs_) + ".out")).string(),
                                    (dir_ / "logs" / (std::to_string(runs_) + ".err")).string());
  }

  Outcome finish(pid_t pid) {
    int status = 0;
    waitpid(pid, &status, 0);
    Outcome r;
    r.exited = WIFEXITED(status);
    r.code = r.exited ? WEXITSTATUS(status) : -1;
    r.out = slurp(dir_ / "logs" / (std::to_string(runs_) + ".out"));
    r.err = slurp(dir_ / "logs" / (std::to_string(runs_) + ".err"));
    return r;
  }

  Outcome vpsim(const std::vector<std::string>& args) { return finish(start(args)); }

  Outcome golden_tiny(const fs::path& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"golden"};
    args.insert(args.end(), kTiny.begin(), kTiny.end());
    args.insert(args.end(), extra.begin(), extra.end());
    args.insert(args.end(), {"--out", out.string()});
    return vpsim(args);
  }

  // Files under `d` (none if it does not exist).
  static std::vector<std::string> files_in(const fs::path& d) {
    std::vector<std::string> names;
    if (!fs::exists(d)) return names;
    for (const auto& e : fs::recursive_directory_iterator(d)) names.push_back(e.path().string());
    return names;
  }

  static bool bit_identical(const fs::path& a, const fs::path& b) {
    return vpsim::compare_images(vpsim::read_image(a.string()), vpsim::read_image(b.string())).bit_exact;
  }

  fs::path dir_;
  int runs_ = 0;
};

const char* const kOutputs[] = {"base_plane.exr", "image.exr", "image.png", "scene.toml", "summary.json"};

TEST_F(Cli, GoldenWritesAllFiles) {
  const Outcome r = golden_tiny(dir_ / "out");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(r.out.rfind("golden: 64x64 image", 0), 0u) << r.out;
  for (const char* name : kOutputs) {
    EXPECT_TRUE(fs::is_regular_file(dir_ / "out" / name)) << name;
    EXPECT_NE(r.out.find((dir_ / "out" / name).string()), std::string::npos) << "path not printed: " << name;
  }
  EXPECT_EQ(files_in(dir_ / "out").size(), std::size(kOutputs)) << "temporaries left?";

  const auto summary = nlohmann::json::parse(slurp(dir_ / "out" / "summary.json"));
  EXPECT_TRUE(summary["host"]["wall_s"].is_number());
  EXPECT_TRUE(summary["host"]["samples_per_s"].is_number());
  EXPECT_GT(summary["stats"]["samples"].get<double>(), 0);
  EXPECT_EQ(summary["volume"]["dims"], nlohmann::json({16, 16, 16}));
  EXPECT_EQ(summary["frame"]["image"], nlohmann::json({64, 64}));
  EXPECT_TRUE(summary["host"]["hardware_threads"].is_number());

  const vpsim::Image image = vpsim::read_image((dir_ / "out" / "image.png").string());
  EXPECT_EQ(image.width, 64);
  EXPECT_EQ(image.height, 64);
}

TEST_F(Cli, ResolvedSceneRendersTheSameBasePlane) {
  ASSERT_EQ(golden_tiny(dir_ / "a").code, 0);
  const Outcome r = vpsim({"golden", "--scene", (dir_ / "a" / "scene.toml").string(), "--out", (dir_ / "b").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(bit_identical(dir_ / "a" / "base_plane.exr", dir_ / "b" / "base_plane.exr"));
  EXPECT_TRUE(bit_identical(dir_ / "a" / "image.exr", dir_ / "b" / "image.exr"));
}

TEST_F(Cli, ThreadCountDoesNotChangeTheBasePlane) {
  ASSERT_EQ(golden_tiny(dir_ / "t1", {"--threads", "1"}).code, 0);
  ASSERT_EQ(golden_tiny(dir_ / "t2", {"--threads", "2"}).code, 0);
  EXPECT_TRUE(bit_identical(dir_ / "t1" / "base_plane.exr", dir_ / "t2" / "base_plane.exr"));
}

TEST_F(Cli, CompareReportsBitExactOrTheFirstDifference) {
  vpsim::Image a(8, 4);
  for (auto& p : a.pixels) p = {0.25f, 0.5f, 0.75f, 1.0f};
  vpsim::Image b = a;
  b.at(3, 2).b = 0.125f;
  b.at(5, 3).r = 0.375f;
  const std::string pa = (dir_ / "a.exr").string(), pb = (dir_ / "b.exr").string();
  vpsim::write_exr(pa, a);
  vpsim::write_exr(pb, b);

  Outcome same = vpsim({"compare", pa, pa});
  EXPECT_EQ(same.code, 0) << same.err;
  EXPECT_EQ(same.out, "bit-exact\n");

  Outcome diff = vpsim({"compare", pa, pb});
  EXPECT_EQ(diff.code, 3) << diff.err;
  EXPECT_NE(diff.out.find("differ: 2 of 32 pixels"), std::string::npos) << diff.out;
  EXPECT_NE(diff.out.find("first difference at (3, 2)"), std::string::npos) << diff.out;
  EXPECT_NE(diff.out.find("0.125"), std::string::npos) << diff.out;
  EXPECT_NE(diff.out.find("max error: 0.625 at (3, 2) channel 2"), std::string::npos) << diff.out;
  EXPECT_NE(diff.out.find("PSNR"), std::string::npos) << diff.out;

  // The comparison in-process agrees with the command.
  const vpsim::ImageComparison c = vpsim::compare_images(a, b);
  EXPECT_FALSE(c.bit_exact);
  EXPECT_EQ(c.differing_pixels, 2);
  EXPECT_EQ(c.first_b.b, 0.125f);
}

TEST_F(Cli, PngHoldsRoundedClampedLinearValues) {
  vpsim::Image image(5, 1);
  const float in[5] = {0.5f, -1.0f, 2.0f, std::nanf(""), 0.2f};
  for (int x = 0; x < 5; ++x) image.at(x, 0) = {in[x], in[x], in[x], 0.25f};
  const std::string path = (dir_ / "a.png").string();
  vpsim::write_png(path, image);
  const vpsim::Image back = vpsim::read_image(path);
  const int expected[5] = {128, 0, 255, 0, 51};  // round(127.5), clamp, clamp, NaN, 0.2 * 255
  for (int x = 0; x < 5; ++x) {
    EXPECT_EQ(std::lround(back.at(x, 0).r * 255.0f), expected[x]) << x;  // OIIO reads v8 / 255
    EXPECT_EQ(back.at(x, 0).a, 1.0f) << "RGB files read with alpha 1";
  }
}

TEST_F(Cli, CompareOfUnreadableOrDifferentlySizedImagesExits2) {
  const std::string small = (dir_ / "small.exr").string(), big = (dir_ / "big.exr").string();
  vpsim::write_exr(small, vpsim::Image(4, 4));
  vpsim::write_exr(big, vpsim::Image(8, 4));
  Outcome sizes = vpsim({"compare", small, big});
  EXPECT_EQ(sizes.code, 2);
  EXPECT_EQ(count_lines(sizes.err), 1) << sizes.err;
  EXPECT_NE(sizes.err.find("size"), std::string::npos) << sizes.err;

  Outcome missing = vpsim({"compare", small, (dir_ / "missing.exr").string()});
  EXPECT_EQ(missing.code, 2);
  EXPECT_EQ(count_lines(missing.err), 1) << missing.err;
  EXPECT_NE(missing.err.find("missing.exr"), std::string::npos) << missing.err;
}

TEST_F(Cli, RenderedImagesCompareThroughTheCommand) {
  ASSERT_EQ(golden_tiny(dir_ / "a").code, 0);
  ASSERT_EQ(golden_tiny(dir_ / "b", {"-p", "view.azimuth=47"}).code, 0);
  const std::string a = (dir_ / "a" / "image.exr").string(), b = (dir_ / "b" / "image.exr").string();
  EXPECT_EQ(vpsim({"compare", a, a}).code, 0);
  EXPECT_EQ(vpsim({"compare", a, b}).code, 3);
}

TEST_F(Cli, InfoDescribesTheVolume) {
  const Outcome r = vpsim({"info", "builtin:sphere?n=16"});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* item : {"dims: 16 x 16 x 16\n", "source type: ", "spacing: ", "bits: ", "window: ",
                           "voxel range: ", "source range: "})
    EXPECT_NE(r.out.find(item), std::string::npos) << "missing '" << item << "' in\n" << r.out;
}

TEST_F(Cli, BadInputExits2WithOneLineAndNoFiles) {
  std::ofstream(dir_ / "a_file") << "x";
  struct Case {
    std::vector<std::string> args;
    std::string named;  // the problem the message must name
  };
  const std::vector<std::string> tiny_volume = {"--volume", "builtin:sphere?n=16"};
  const Case cases[] = {
      {{"--volume", (dir_ / "missing.nii").string()}, "missing.nii"},
      {{"-p", "view.no_such_key=1"}, "no_such_key"},
      {{"-p", "view.width"}, "view.width"},
      {{"--scene", (dir_ / "nope.toml").string()}, "nope.toml"},
      {{"--threads", "-3"}, "--threads"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"golden", "-p", "view.width=64", "-p", "view.height=64"};
    if (c.args[0] != "--volume") args.insert(args.end(), tiny_volume.begin(), tiny_volume.end());
    args.insert(args.end(), c.args.begin(), c.args.end());
    args.insert(args.end(), {"--out", (dir_ / "out").string()});
    const Outcome r = vpsim(args);
    EXPECT_EQ(r.code, 2) << c.named << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_EQ(r.err.rfind("vpsim: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(c.named), std::string::npos) << r.err;
    EXPECT_TRUE(files_in(dir_ / "out").empty()) << c.named;
  }

  const Outcome file_out = golden_tiny(dir_ / "a_file");
  EXPECT_EQ(file_out.code, 2);
  EXPECT_NE(file_out.err.find("a_file"), std::string::npos) << file_out.err;

  const Outcome no_command = vpsim({});
  EXPECT_EQ(no_command.code, 2);
  EXPECT_EQ(count_lines(no_command.err), 1) << no_command.err;
}

// A write that fails late (here: the fourth file is blocked by a directory)
// takes the files already written with it.
TEST_F(Cli, FailedWriteRemovesTheFilesAlreadyWritten) {
  fs::create_directories(dir_ / "out" / "scene.toml");
  const Outcome r = golden_tiny(dir_ / "out");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("scene.toml"), std::string::npos) << r.err;
  const std::vector<std::string> left = files_in(dir_ / "out");
  EXPECT_EQ(left, std::vector<std::string>{(dir_ / "out" / "scene.toml").string()});
}

TEST_F(Cli, HelpExits0ForEveryCommand) {
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"--help"}, {"golden", "--help"}, {"info", "--help"}, {"compare", "--help"}}) {
    const Outcome r = vpsim(args);
    EXPECT_EQ(r.code, 0) << args[0];
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << r.out;
  }
}

// A render long enough to be interrupted: the signal must remove everything.
class CliInterrupt : public Cli {
 protected:
  // Whether process `pid` has a handler for `sig` (SigCgt in /proc/PID/status).
  static bool catches(pid_t pid, int sig) {
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    for (std::string line; std::getline(status, line);)
      if (line.rfind("SigCgt:", 0) == 0) return (std::stoull(line.substr(7), nullptr, 16) >> (sig - 1)) & 1;
    return false;
  }

  void interrupt(int sig, int expected_code) {
    const pid_t pid = start({"golden", "--volume", "builtin:shepp-logan?n=128", "-p", "sampling.supersampling=8",
                             "-p", "view.width=2048", "-p", "view.height=2048", "--out", (dir_ / "out").string()});
    // Signal only once the handlers are in place (startup can take long on a
    // loaded machine), then give it a moment to be in the middle of the work.
    for (int i = 0; i < 1000 && !catches(pid, sig); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << slurp(dir_ / "logs" / "1.err");
      GTEST_SKIP() << "the render finished before the signal";
    }
    kill(pid, sig);
    const Outcome r = finish(pid);
    if (r.exited && r.code == 0) GTEST_SKIP() << "the render finished before the signal";
    EXPECT_TRUE(r.exited) << "killed by the signal instead of handling it";
    EXPECT_EQ(r.code, expected_code) << r.err;
    const std::vector<std::string> left = files_in(dir_ / "out");
    EXPECT_TRUE(left.empty()) << left.size() << " files left, first " << left.front();
  }
};

TEST_F(CliInterrupt, SigintExits130AndLeavesNothing) { interrupt(SIGINT, 130); }
TEST_F(CliInterrupt, SigtermExits143AndLeavesNothing) { interrupt(SIGTERM, 143); }

}  // namespace
