// `vpsim fps`: one scene on a set of hardware configurations, as a table
// (terminal, Markdown, CSV) of cycles, frame rate, samples/s, stall shares,
// SDRAM bandwidth and on-chip SRAM, with the published figure beside each
// entry that has one. The comparison sets are hwmodel/presets/fps/NAME.toml;
// docs/hwmodel.md ("Comparison sets") describes the file and the columns.
#pragma once

#include <functional>
#include <string>

namespace CLI {
class App;
}

namespace vpsim {

struct FpsCommand {
  CLI::App* app = nullptr;                            // the subcommand: run() if it was given
  std::function<int(const std::string& command)> run;  // the command line, for the outputs
};

// Adds the `fps` subcommand and its options to `app`.
FpsCommand add_fps_command(CLI::App& app);

}  // namespace vpsim
