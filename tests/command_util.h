// Helpers of the tests that run the vpsim binary (VPSIM_BINARY) through a
// shell: its exit code and what it printed, and whole files as text.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace vpsim::test {

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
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

}  // namespace vpsim::test
