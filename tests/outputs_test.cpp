// Outputs whole or absent, whatever ends the process (docs/reliability.md,
// "Outputs under limits, signals and concurrent runs"): the vpsim binary
// (VPSIM_BINARY) under a file-size limit, killed by each handled signal in
// the middle of a traced run, writing its error into a closed pipe, given
// trace names that collide with its outputs, and run twice into one --out.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <iostream>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/command_util.h"

namespace {

namespace fs = std::filesystem;
using vpsim::test::slurp;

struct Outcome {
  int code = -1;    // exit status; -1 if a signal ended it
  int signal = 0;   // the signal that ended it, if one did
  std::string err;  // what it printed on stderr (when not to a pipe)
};

using vpsim::test::Launch;

int count_lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

class Outputs : public vpsim::test::ScratchDirTest {
 protected:
  // Starts vpsim in dir_ with default signal dispositions (whatever the test
  // runner ignores) and stdout, stderr in dir_/logs.
  pid_t start(const std::vector<std::string>& args, const Launch& how = {}) {
    ++runs_;
    fs::create_directories(dir_ / "logs");
    return vpsim::test::spawn_vpsim(args, dir_.string(), (dir_ / "logs" / (std::to_string(runs_) + ".out")).string(),
                                    (dir_ / "logs" / (std::to_string(runs_) + ".err")).string(), how);
  }

  Outcome finish(pid_t pid, int run) {
    int status = 0;
    waitpid(pid, &status, 0);
    Outcome r;
    if (WIFEXITED(status)) r.code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
    r.err = slurp(dir_ / "logs" / (std::to_string(run) + ".err"));
    return r;
  }

  Outcome vpsim(const std::vector<std::string>& args, const Launch& how = {}) {
    const pid_t pid = start(args, how);
    return finish(pid, runs_);
  }

  // Every file and directory under `d` (none if it does not exist).
  static std::vector<std::string> files_in(const fs::path& d) {
    std::vector<std::string> names;
    if (!fs::exists(d)) return names;
    for (const auto& e : fs::recursive_directory_iterator(d)) names.push_back(e.path().lexically_relative(d).string());
    std::sort(names.begin(), names.end());
    return names;
  }

  int runs_ = 0;
};

// A small golden render: 128² like the reproducer, from a 32³ volume.
std::vector<std::string> golden_args(const fs::path& out, const std::string& azimuth = "30") {
  return {"golden", "--volume", "builtin:marschner-lobb?n=32", "--threads", "1", "-p", "view.width=128",
          "-p", "view.height=128", "-p", "view.azimuth=" + azimuth, "--out", out.string()};
}

// A hardware run with all three traces (a VCD window of every signal).
std::vector<std::string> traced_run_args(const fs::path& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {"run",          "--volume",      "builtin:marschner-lobb?n=64",
                                "--trace-vcd",  "t.vcd",         "--trace-window",
                                "0:50000",     "--trace-csv",   "p.csv",
                                "--trace-timeline", "tl.json",   "--out",
                                out.string()};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

const std::vector<std::string> kGoldenFiles = {"base_plane.exr", "image.exr", "image.png", "scene.toml",
                                               "summary.json"};

// --- item 1: a file-size limit ---

// Past RLIMIT_FSIZE the write fails (EFBIG) through the ordinary error path:
// one line, exit 2, and the files already renamed into place removed again.
TEST_F(Outputs, FileSizeLimitFailsTheWriteAndLeavesNothing) {
  ASSERT_EQ(vpsim(golden_args(dir_ / "ref")).code, 0);
  const uintmax_t base = fs::file_size(dir_ / "ref" / "base_plane.exr"), image = fs::file_size(dir_ / "ref" / "image.exr");
  ASSERT_LT(base, image) << "the limit below must let base_plane.exr through and stop image.exr";

  const Outcome r = vpsim(golden_args(dir_ / "o"), {.fsize = rlim_t(image - 1)});
  EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal;
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("vpsim: error: cannot write ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("image.exr"), std::string::npos) << r.err;
  EXPECT_EQ(files_in(dir_ / "o"), std::vector<std::string>{}) << "base_plane.exr or a temporary left";
  EXPECT_FALSE(fs::exists(dir_ / "o")) << "the directory the run created stays";
}

// The same for a trace streamed while the run goes on (AtomicStream).
TEST_F(Outputs, FileSizeLimitMidTraceLeavesNothing) {
  const Outcome r = vpsim(traced_run_args(dir_ / "o"), {.fsize = 3000000});
  EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal;
  EXPECT_EQ(r.code, 2) << r.err;
  const size_t error = r.err.find("vpsim: ");  // after the trace's size note
  ASSERT_NE(error, std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err.substr(error)), 1) << r.err;
  EXPECT_EQ(r.err.substr(error), "vpsim: error: cannot write " + (dir_ / "o" / "t.vcd").string() + ": File too large\n");
  EXPECT_FALSE(fs::exists(dir_ / "o")) << "left: " << files_in(dir_ / "o").size() << " files";
}

// --- item 2: signals ---

class OutputsSignal : public Outputs, public ::testing::WithParamInterface<int> {};

// Killed in the middle of a traced run (stopped there first, so the signal
// cannot come too late): exit 128 + signal, no trace temporary left, and the
// directory the run created removed.
TEST_P(OutputsSignal, MidTraceExits128PlusSignalAndLeavesNothing) {
  const int sig = GetParam();
  const fs::path out = dir_ / "o";
  const pid_t pid = start(traced_run_args(out));
  const fs::path tmp = out / ("t.vcd.tmp." + std::to_string(pid));
  bool stopped = false;
  for (int i = 0; i < 20000 && !stopped; ++i) {
    if (fs::exists(tmp)) {
      stopped = kill(pid, SIGSTOP) == 0;
      break;
    }
    int status = 0;
    ASSERT_NE(waitpid(pid, &status, WNOHANG), pid) << "the run ended before its trace temporaries were seen";
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(stopped) << "no trace temporary " << tmp;
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, WUNTRACED), pid);
  ASSERT_TRUE(WIFSTOPPED(status));
  EXPECT_TRUE(fs::exists(tmp)) << "stopped after the run: the test proves nothing";
  kill(pid, sig);
  kill(pid, SIGCONT);
  const Outcome r = finish(pid, runs_);
  EXPECT_EQ(r.signal, 0) << "killed by the signal instead of handling it";
  EXPECT_EQ(r.code, 128 + sig) << r.err;
  EXPECT_FALSE(fs::exists(out)) << "left: " << files_in(out).size() << " files";
}

INSTANTIATE_TEST_SUITE_P(Signals, OutputsSignal, ::testing::Values(SIGHUP, SIGINT, SIGQUIT, SIGPIPE, SIGTERM),
                         [](const ::testing::TestParamInfo<int>& p) { return std::string(sigabbrev_np(p.param)); });

// Whether process `pid` holds a flock (/proc/locks).
bool holds_flock(pid_t pid) {
  std::string field = std::to_string(pid);  // a field of its own
  field.insert(field.begin(), ' ');
  field.push_back(' ');
  std::ifstream locks("/proc/locks");
  for (std::string line; std::getline(locks, line);)
    if (line.find("FLOCK") != std::string::npos && line.find(field) != std::string::npos)
      return true;
  return false;
}

// Waits until `pid` holds its --out (it is then in the middle of its run).
bool wait_for_lock(pid_t pid) {
  for (int i = 0; i < 10000; ++i) {
    if (holds_flock(pid)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

// Under nohup a hangup is ignored: the run ends normally with all its files.
TEST_F(Outputs, NohupIgnoresTheHangup) {
  const pid_t pid = start(traced_run_args(dir_ / "o"), {.ignore_hup = true});
  ASSERT_TRUE(wait_for_lock(pid));
  ASSERT_EQ(kill(pid, SIGSTOP), 0);  // so that the hangup comes mid-run
  kill(pid, SIGHUP);
  kill(pid, SIGCONT);
  const Outcome r = finish(pid, runs_);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(files_in(dir_ / "o").size(), 10u);
}

// `vpsim run ... 2>&1 | head -1`: the reader goes away after the first
// progress line; the next one raises SIGPIPE: exit 141, nothing left.
TEST_F(Outputs, StderrReaderGoneMidRunExits141AndLeavesNothing) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const fs::path out = dir_ / "o";
  // The first line is a trace's size note; progress lines and the notes of
  // the traces renamed into place follow.
  const pid_t pid = start(traced_run_args(out), {.stderr_fd = fds[1], .close_in_child = fds[0]});
  close(fds[1]);
  std::string first;
  char c = 0;
  while (read(fds[0], &c, 1) == 1 && c != '\n') first += c;
  close(fds[0]);  // head -1 exits
  const Outcome r = finish(pid, runs_);
  EXPECT_EQ(r.signal, 0) << "killed by SIGPIPE instead of handling it";
  EXPECT_EQ(r.code, 141) << "first line: " << first;
  EXPECT_FALSE(fs::exists(out)) << "left: " << files_in(out).size() << " files";
}

// The error message itself written into a closed pipe: no loop, no hang, and
// the files already written are gone (the message is printed after them).
TEST_F(Outputs, ErrorIntoAClosedPipeExits141AndLeavesNothing) {
  fs::create_directories(dir_ / "o" / "scene.toml");  // the 4th file fails
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  close(fds[0]);
  const Outcome r = vpsim(golden_args(dir_ / "o"), {.stderr_fd = fds[1]});
  close(fds[1]);
  EXPECT_EQ(r.signal, 0);
  EXPECT_EQ(r.code, 141);
  EXPECT_EQ(files_in(dir_ / "o"), std::vector<std::string>{"scene.toml"});
}

// --- item 5: trace names and numbers ---

// Every name of a run's output, the GTKWave file beside the VCD, and one
// trace's name given to another: one line, exit 2, before any work (no
// directory made), naming both.
TEST_F(Outputs, TraceNameCollidingWithAnOutputOrATraceIsRefused) {
  struct Case {
    std::vector<std::string> traces;
    std::string named;
  };
  std::vector<Case> cases;
  for (const char* name : {"base_plane.exr", "image.exr", "image.png", "scene.toml", "hw.toml", "stats.json"})
    cases.push_back({{"--trace-csv", name}, name});
  cases.push_back({{"--trace-vcd", "t.vcd", "--trace-csv", "t.vcd"}, "t.vcd"});
  cases.push_back({{"--trace-vcd", "t.vcd", "--trace-timeline", "t.gtkw"}, "t.gtkw"});
  cases.push_back({{"--trace-timeline", "x", "--trace-csv", "x"}, "--trace-timeline"});
  cases.push_back({{"--trace-csv", (dir_ / "o" / "stats.json").string()}, "stats.json"});  // absolute
  cases.push_back({{"--trace-csv", "sub/../hw.toml"}, "hw.toml"});
  for (const Case& c : cases) {
    std::vector<std::string> args = {"run", "--volume", "builtin:sphere?n=16", "-p", "view.width=32", "-p",
                                     "view.height=32"};
    args.insert(args.end(), c.traces.begin(), c.traces.end());
    args.insert(args.end(), {"--out", (dir_ / "o").string()});
    const Outcome r = vpsim(args);
    EXPECT_EQ(r.code, 2) << c.named << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_EQ(r.err.rfind("vpsim: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find("same file"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.named), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "o")) << c.named;
  }
  // Through a link to the directory itself.
  fs::create_directories(dir_ / "o");
  fs::create_directory_symlink(".", dir_ / "o" / "self");
  const Outcome r = vpsim({"run", "--volume", "builtin:sphere?n=16", "--trace-csv", "self/stats.json", "--out",
                           (dir_ / "o").string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("same file"), std::string::npos) << r.err;
}

TEST_F(Outputs, NegativeOrOverflowingCountsAreRefused) {
  const std::vector<std::vector<std::string>> cases = {
      {"--trace-timeline", "tl.json", "--trace-counter-period", "-1"},
      {"--trace-timeline", "tl.json", "--trace-counter-period", "18446744073709551616"},
      {"--trace-timeline", "tl.json", "--trace-min-stall", "-5"},
      {"--trace-timeline", "tl.json", "--trace-counter-period", "1e3"},
      {"--trace-vcd", "t.vcd", "--trace-max-mb", "-1"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args = {"run", "--volume", "builtin:sphere?n=16"};
    args.insert(args.end(), c.begin(), c.end());
    args.insert(args.end(), {"--out", (dir_ / "o").string()});
    const Outcome r = vpsim(args);
    EXPECT_EQ(r.code, 2) << c[2] << " " << c[3] << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c[2]), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("expected a whole number"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "o"));
  }
}

// --- item 6: one run at a time in a directory ---

// A directory held by another process: refused at once, nothing written into
// it, nothing left (the lock is on the directory itself: no lock file).
TEST_F(Outputs, LockedOutFailsAtOnceWithOneLine) {
  fs::create_directories(dir_ / "o");
  const int fd = open((dir_ / "o").c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::vector<std::string> fps_args = {"fps", "--volume", "builtin:sphere?n=8", "--preset", "vp500",
                                             "--out", (dir_ / "o").string()};
  for (const auto& args : {golden_args(dir_ / "o"), traced_run_args(dir_ / "o"), fps_args}) {
    const auto t0 = std::chrono::steady_clock::now();
    const Outcome r = vpsim(args);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("is in use by another vpsim run"), std::string::npos) << r.err;
    EXPECT_LT(s, 10.0) << "waited for the lock";
    EXPECT_EQ(files_in(dir_ / "o"), std::vector<std::string>{});
  }
  close(fd);
  ASSERT_EQ(vpsim(golden_args(dir_ / "o")).code, 0) << "the lock is gone with its holder";
  EXPECT_EQ(files_in(dir_ / "o"), kGoldenFiles) << "a lock file or temporary left";
}

// A real second vpsim while the first one runs (stopped, so that it cannot
// end first): the second fails, the first then writes its whole set.
TEST_F(Outputs, SecondRunWhileTheFirstHoldsTheDirectoryFails) {
  const pid_t first = start(traced_run_args(dir_ / "o"));
  const int first_run = runs_;
  ASSERT_TRUE(wait_for_lock(first)) << "the first run never locked its --out";
  ASSERT_EQ(kill(first, SIGSTOP), 0);
  const Outcome second = vpsim(golden_args(dir_ / "o"));
  kill(first, SIGCONT);
  EXPECT_EQ(second.code, 2) << second.err;
  EXPECT_EQ(count_lines(second.err), 1) << second.err;
  EXPECT_NE(second.err.find("is in use by another vpsim run"), std::string::npos) << second.err;
  const Outcome r = finish(first, first_run);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(files_in(dir_ / "o"), (std::vector<std::string>{"base_plane.exr", "hw.toml", "image.exr", "image.png",
                                                            "p.csv", "scene.toml", "stats.json", "t.gtkw", "t.vcd",
                                                            "tl.json"}));
}

// The reproducer: pairs started at once, rendering different views.
// Each pair leaves the whole set of one run: the image matches the scene.
// Without the lock the mix came in 2 of 12 pairs, so 4 pairs may miss it:
// SecondRunWhileTheFirstHoldsTheDirectoryFails is the deterministic check.
TEST_F(Outputs, ConcurrentPairsLeaveTheFilesOfOneRun) {
  ASSERT_EQ(vpsim(golden_args(dir_ / "ref30", "30")).code, 0);
  ASSERT_EQ(vpsim(golden_args(dir_ / "ref60", "60")).code, 0);
  const std::string png30 = slurp(dir_ / "ref30" / "image.png"), png60 = slurp(dir_ / "ref60" / "image.png");
  ASSERT_NE(png30, png60);
  int refused = 0;
  for (int pair = 0; pair < 4; ++pair) {
    const fs::path out = dir_ / ("pair" + std::to_string(pair));
    const pid_t a = start(golden_args(out, "30"));
    const int ra = runs_;
    const pid_t b = start(golden_args(out, "60"));
    const int rb = runs_;
    const Outcome oa = finish(a, ra), ob = finish(b, rb);
    for (const Outcome& o : {oa, ob}) {
      EXPECT_TRUE(o.code == 0 || (o.code == 2 && o.err.find("is in use by another vpsim run") != std::string::npos))
          << o.code << ": " << o.err;
      refused += o.code == 2;
    }
    EXPECT_TRUE(oa.code == 0 || ob.code == 0) << "pair " << pair << ": neither ran";
    ASSERT_EQ(files_in(out), kGoldenFiles) << "pair " << pair;
    const std::string scene = slurp(out / "scene.toml"), png = slurp(out / "image.png");
    const bool is30 = scene.find("azimuth = 30") != std::string::npos;
    EXPECT_NE(is30, scene.find("azimuth = 60") != std::string::npos) << scene;
    EXPECT_EQ(png, is30 ? png30 : png60) << "pair " << pair << ": image of one run beside scene.toml of the other";
  }
  std::cout << "concurrent pairs: " << refused << " of 4 second runs refused\n";
}

}  // namespace
