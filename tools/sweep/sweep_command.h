// `vpsim sweep`: the points of a sweep file on local worker processes, into
// a resumable folder of per-point results and one table; shards and single
// points for batch systems and GNU parallel, and `vpsim sweep merge` of their
// folders (docs/design-space.md).
#pragma once

#include <functional>
#include <string>

namespace CLI {
class App;
}

namespace vpsim {

struct SweepCommand {
  CLI::App* app = nullptr;                            // the subcommand: run() if it was given
  std::function<int(const std::string& command)> run;  // the command line
};

// Adds the `sweep` subcommand (and its `merge`) to `app`.
SweepCommand add_sweep_command(CLI::App& app);

}  // namespace vpsim
