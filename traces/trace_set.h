// The traces a run switches on (docs/traces.md): a VCD waveform, a Perfetto
// timeline, a per-plane CSV, any of them. TraceSet is the one observer the
// chip calls per cycle; it forwards to the writers that are on. Each writer
// streams into a temporary file; commit() renames them into place with the
// run's other outputs, so traces too appear whole or not at all.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "hwmodel/chip_probes.h"
#include "traces/files/atomic_file.h"

namespace vpsim {

class VcdWriter;
class TimelineWriter;
class SliceCsvWriter;

struct TraceOptions {
  std::string vcd, timeline, csv;  // paths; empty: off
  std::string signals = "*";       // --trace-signals
  std::string window;              // --trace-window "A:B" (cycles, B exclusive); empty: the whole run
  uint64_t max_mb = 2048;          // --trace-max-mb (decimal MB)
  uint64_t counter_period = 0;     // --trace-counter-period (cycles; 0: automatic)
  uint64_t min_stall = 1;          // --trace-min-stall (cycles)
  // The run, named in every trace: the command and the resolved configuration
  // (paths of hw.toml and scene.toml, and their text).
  std::string command, hw_path, scene_path, hw_toml, scene_toml;
};

struct CycleWindow {
  uint64_t begin = 0, end = UINT64_MAX;  // end exclusive
};
// "A:B", "A:" or ":B" in cycles; InputError naming --trace-window otherwise.
CycleWindow parse_window(const std::string& text);

// Every check of the options that needs no run, for a caller to make before
// any work (TraceSet makes them again): the window and the limits, and that
// no two files of the run are one file. `outputs` are the run's other files;
// the traces' own (the VCD's GTKWave file too) are compared with them and
// with each other, by directory (symbolic links resolved) and name.
// InputError naming the flags and the file.
void check_trace_options(const TraceOptions& options, const std::vector<std::string>& outputs);

class TraceSet final : public hw::ChipObserver {
 public:
  // Validates the options and opens every trace's temporary file (InputError
  // naming the flag or the path). Notes (sizes) go to `notes`.
  TraceSet(const TraceOptions& options, std::ostream& notes);
  ~TraceSet() override;
  bool empty() const { return !vcd_ && !timeline_ && !csv_; }

  void attach(const hw::ChipProbes& probes) override;
  void cycle(uint64_t now) override;
  void finish(uint64_t cycles) override;

  // Adds each trace's path to `files`, then renames it into place; prints sizes.
  void commit(FileSet& files);

 private:
  TraceOptions options_;
  CycleWindow window_;
  std::ostream& notes_;
  std::unique_ptr<VcdWriter> vcd_;
  std::unique_ptr<TimelineWriter> timeline_;
  std::unique_ptr<SliceCsvWriter> csv_;
};

}  // namespace vpsim
