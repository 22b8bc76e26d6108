// VCD waveforms (IEEE 1364 value change dump) of the chip's probes, for GTKWave.
//
// One $scope per segment of the dotted probe names (interp.lerp_i.busy sits in
// scope interp, scope lerp_i); signed probes are `integer`, others `wire`.
// Signals are chosen by comma-separated glob patterns (fnmatch) and cycles by
// a window [begin, end). Time 0 is the window's first cycle (so the file opens
// on it; chip.cycle shows the absolute cycle) and one cycle is one period of the
// modelled clock ($timescale 1 ns, or 1 ps when the period is not whole ns).
// `#0` and `$dumpvars` with every value come first, then only the changes.
//
// Beside it goes a GTKWave save file that opens it with the pipeline's main
// signals on screen: `gtkwave trace.vcd trace.gtkw`.
//
// Before anything is written the size is estimated (at the probes' expected
// change rates, and at most: every signal changing every cycle) and reported;
// an estimate above the limit is refused, and so is a file that grows past it
// anyway while the run goes on.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/probe.h"
#include "traces/files/atomic_file.h"

namespace vpsim {

// Indices of the probes matching any of `patterns` ("pipe0.*,voxmem.m0.*"), in
// registration order; InputError naming `flag` and the pattern if one matches none.
std::vector<size_t> select_signals(const sim::ProbeSet& probes, const std::string& patterns, const std::string& flag);

// The GTKWave save file written beside a VCD: `trace.gtkw` for `trace.vcd`,
// `NAME.gtkw` for any other NAME.
std::string vcd_save_file_path(const std::string& vcd);

// The GTKWave view's groups of signals (a vp500 chip's names; a signal a
// chip lacks, or that is not selected, is left out of the view).
struct VcdViewGroup {
  std::string heading;
  std::vector<std::string> signals;
};
std::vector<VcdViewGroup> vcd_view_groups();

struct VcdOptions {
  std::string path;
  std::string signals = "*";
  uint64_t begin = 0, end = UINT64_MAX;  // cycles; end exclusive
  uint64_t max_bytes = uint64_t(2048) * 1000000;  // --trace-max-mb, decimal MB
  std::string comment;  // the run and its resolved config, for $comment
};

class VcdWriter {
 public:
  explicit VcdWriter(VcdOptions options);  // opens the temporary file
  // Selects the signals, reports the bound on `notes`, writes the header.
  void attach(const sim::ProbeSet& probes, double clock_mhz, uint64_t estimated_cycles, std::ostream& notes);
  void cycle(uint64_t now) {
    if (now + 1 < options_.begin || now >= options_.end) return;
    if (now + 1 == options_.begin) return sampler_->start();
    dump(now);
  }
  void finish(uint64_t cycles);  // InputError if the window held no cycle of the run
  AtomicStream& stream() { return stream_; }
  // The GTKWave save file beside the VCD (`trace.gtkw` for `trace.vcd`): the main
  // signals of the pipeline in groups, zoomed to the window's first cycles.
  AtomicStream& save_file() { return save_; }

  // Bytes for `cycles` cycles of the selected signals, header included: at
  // most (every signal changing every cycle), and expected (at the probes'
  // change rates, measured on a vp500 frame; within 2x of the real size).
  uint64_t bound(uint64_t cycles) const { return header_bytes_ + cycles * per_cycle_bytes_; }
  uint64_t expected(uint64_t cycles) const { return header_bytes_ + uint64_t(double(cycles) * expected_per_cycle_); }

 private:
  void dump(uint64_t now);
  void write_time(uint64_t now);
  void write_value(size_t k, uint64_t v);

  void write_save_file();

  VcdOptions options_;
  AtomicStream stream_, save_;
  std::optional<sim::ProbeSampler> sampler_;
  std::vector<std::string> ids_;
  std::vector<uint64_t> last_;
  bool dumped_ = false;
  uint64_t time_num_ = 1, time_den_ = 1;  // time units per cycle, as a fraction
  uint64_t header_bytes_ = 0, per_cycle_bytes_ = 0;
  double expected_per_cycle_ = 0;
  std::string line_;
};

}  // namespace vpsim
