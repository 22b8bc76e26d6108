// A time series per sample plane (and section) as CSV: one row per plane in
// issue order. Row n covers the cycles from the one after the sequencer issued
// plane n-1's last group to the one in which it issued plane n's last group;
// the first row starts at cycle 0 (the first slices' load), the last runs to
// the end of the frame (the pipeline's drain and the compositor's flush), so
// the rows' cycles add up to the frame's. In each row: every unit's busy,
// starved, blocked and stalled cycles, and what the memory system moved.
// Comment lines (`#`) name the run, its resolved config and each column's unit.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hwmodel/chip_probes.h"
#include "traces/files/atomic_file.h"

namespace vpsim {

class SliceCsvWriter {
 public:
  // `comment`: lines naming the run and its config (written after '# ').
  SliceCsvWriter(std::string path, std::string comment);
  void attach(const hw::ChipProbes& probes);
  void cycle(uint64_t now) {
    if (probes_->planes_issued() != issued_) row_end(now + 1);
  }
  void finish(uint64_t cycles);
  AtomicStream& stream() { return stream_; }
  uint64_t rows() const { return rows_; }

 private:
  std::vector<uint64_t> totals() const;  // every counted column, cumulative
  void row_end(uint64_t end);
  void write_row(uint64_t end);

  std::string comment_;
  AtomicStream stream_;
  const hw::ChipProbes* probes_ = nullptr;
  int issued_ = 0;
  uint64_t row_start_ = 0, rows_ = 0;
  int row_section_ = 0;
  std::vector<uint64_t> at_start_;
};

}  // namespace vpsim
