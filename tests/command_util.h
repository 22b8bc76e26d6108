// Helpers of the tests that run the vpsim binary (VPSIM_BINARY): through a
// shell (its exit code and what it printed) or by fork and exec (no shell,
// signals, limits, a timeout, the child's peak memory); and whole files as text.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace vpsim::test {

// A fixture with a scratch directory `dir_` for each test, unique to this
// process too, so two test runs at once (two worktrees, ctest -j) never share
// one. Kept after a failure, for a look at what the command wrote.
class ScratchDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("vpsim_" + std::string(info->test_suite_name()) + "_" + std::to_string(::getpid()) + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// How spawn_vpsim starts the child.
struct Launch {
  rlim_t fsize = RLIM_INFINITY;  // RLIMIT_FSIZE of the child
  int stderr_fd = -1;            // the child's stderr; -1: the file `err`
  int close_in_child = -1;       // a descriptor the child must not keep (the pipe's other end)
  bool ignore_hup = false;       // started under nohup
};

// Starts `vpsim ARGS` in `cwd` by fork and exec, stdout to the file `out` and
// stderr to `err`, with the default disposition of every signal vpsim handles
// (whatever the test runner ignores) and no signal blocked; a hang ends with
// SIGALRM after 120 s instead of blocking the test.
inline pid_t spawn_vpsim(std::vector<std::string> args, const std::string& cwd, const std::string& out,
                         const std::string& err, const Launch& how = {}) {
  args.insert(args.begin(), VPSIM_BINARY);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {  // only async-signal-safe calls until exec
    for (int sig : {SIGHUP, SIGINT, SIGQUIT, SIGPIPE, SIGTERM, SIGXFSZ}) signal(sig, SIG_DFL);
    if (how.ignore_hup) signal(SIGHUP, SIG_IGN);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    if (how.close_in_child >= 0) close(how.close_in_child);
    const int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = how.stderr_fd >= 0 ? how.stderr_fd : open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (o < 0 || e < 0 || chdir(cwd.c_str()) != 0) _exit(127);
    dup2(o, 1);
    dup2(e, 2);
    const rlimit limit{how.fsize, how.fsize};
    if (how.fsize != RLIM_INFINITY && setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(127);
    alarm(120);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

struct CommandResult {
  int code = -1;  // exit status; -1 if it did not exit
  std::string out, err;
};

// `vpsim ARGS` (ARGS as a shell would split them), stdout and stderr kept in
// DIR/out.txt and DIR/err.txt.
inline CommandResult vpsim_command(const std::string& args, const std::filesystem::path& dir) {
  const std::string cmd = std::string(VPSIM_BINARY) + " " + args + " > " + (dir / "out.txt").string() + " 2> " +
                          (dir / "err.txt").string();
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir / "out.txt"), slurp(dir / "err.txt")};
}

struct ExecResult {
  int code = -1;  // exit status; -1 when killed by a signal
  std::string err;
  double seconds = 0;
  long max_rss_kb = 0;  // the child's peak resident set
};

// Runs `vpsim ARGS` in `cwd` without a shell; stdout is dropped, stderr kept
// in cwd/stderr.txt. With `timeout_s`, the child is killed by SIGALRM after
// that many seconds (code -1), so a run that blocks cannot hang the test.
inline ExecResult vpsim_exec(const std::filesystem::path& cwd, std::vector<std::string> args, unsigned timeout_s = 0) {
  args.insert(args.begin(), VPSIM_BINARY);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string dir = cwd.string(), err = (cwd / "stderr.txt").string();
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {  // async-signal-safe calls only until exec
    const int devnull = open("/dev/null", O_WRONLY);
    const int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (devnull < 0 || e < 0 || chdir(dir.c_str()) != 0) _exit(127);
    dup2(devnull, 1);
    dup2(e, 2);
    if (timeout_s) alarm(timeout_s);  // survives exec; SIGALRM's default action ends the process
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  ExecResult r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = slurp(cwd / "stderr.txt");
  r.max_rss_kb = usage.ru_maxrss;
  return r;
}

}  // namespace vpsim::test
