#include "traces/slice_csv.h"

#include "traces/trace_text.h"

namespace vpsim {
namespace {

// The counted columns after section, plane, slice, start_cycle, cycles: per
// unit its four activity stats ("<unit>.busy", ...), then ChipProbes::counters,
// each column named as its stat.
const char* const kActivity[] = {"busy", "starved", "blocked", "stalled"};

}  // namespace

SliceCsvWriter::SliceCsvWriter(std::string path, std::string comment)
    : comment_(std::move(comment)), stream_(std::move(path)) {}

std::vector<uint64_t> SliceCsvWriter::totals() const {
  std::vector<uint64_t> t;
  for (const hw::UnitTrace& u : probes_->units) {
    const hw::Activity& a = *u.activity;
    t.insert(t.end(), {a.busy, a.starved, a.blocked, a.stalled});
  }
  for (const hw::CounterTrace& c : probes_->counters) t.push_back(c.total());
  return t;
}

void SliceCsvWriter::attach(const hw::ChipProbes& probes) {
  probes_ = &probes;
  std::string h = "# vpsim per-plane time series: one row per section and sample plane, in issue order\n";
  for (size_t a = 0; a < comment_.size();) {
    const size_t b = std::min(comment_.find('\n', a), comment_.size());
    h += "# " + comment_.substr(a, b - a) + "\n";
    a = b + 1;
  }
  h += "# clock: " + trace_number(probes.clock_mhz, 6) + " MHz (one cycle = " +
       trace_number(1000 / probes.clock_mhz, 6) + " ns); pipelines: " + std::to_string(probes.pipelines) +
       "; planes: " + std::to_string(probes.planes) + "; sections: " + std::to_string(probes.sections) + "\n";
  h += "# a row covers cycles [start_cycle, start_cycle + cycles): from the cycle after the sequencer issued the "
       "previous plane's last group to the cycle it issued this plane's last group; the first row starts at cycle 0 "
       "(loading the first slices), the last runs to the end of the frame (drain and flush); the rows add up to the "
       "frame's cycles\n";
  h += "# every column after cycles is the stat of its name in stats.json, counted within the row: <unit>.busy/"
       ".starved/.blocked/.stalled: cycles the unit spent so, whatever plane its groups belonged to (starved: no "
       "usable input; blocked: output full; stalled: injected stall); voxmem.*: delivered by the voxel memory and "
       "its commands; slices.reads: slice-memory reads by the sequencer (the banks' slices.bank<q>.reads summed); "
       "loader.slice_writes: slice-memory writes by the loader (edge copies included); samples: samples inside the "
       "volume that reached the compositor (the summary's samples)\n";
  std::string names = "section,plane,slice,start_cycle,cycles", units = "index,index,index,cycle,cycles";
  for (const hw::UnitTrace& u : probes.units)
    for (const char* a : kActivity) {
      names.append(",").append(u.name).append(".").append(a);
      units += ",cycles";
    }
  for (const hw::CounterTrace& c : probes.counters) {
    names += "," + c.name;
    units += "," + c.unit;
  }
  h += "# units: " + units + "\n" + names + "\n";
  stream_.write(h);
  at_start_ = totals();
  for (uint64_t& v : at_start_) v = 0;  // before cycle 0 every counter is 0
  issued_ = probes.planes_issued();
  row_section_ = probes.section();
}

void SliceCsvWriter::write_row(uint64_t end) {
  const std::vector<uint64_t> t = totals();
  const int plane = probes_->plane_order[size_t(issued_ % probes_->planes)];
  std::string r = std::to_string(row_section_) + "," + std::to_string(plane) + "," +
                  std::to_string(probes_->slice_of(plane)) + "," + std::to_string(row_start_) + "," +
                  std::to_string(end - row_start_);
  for (size_t k = 0; k < t.size(); ++k) r.append(",").append(std::to_string(t[k] - at_start_[k]));
  r += "\n";
  stream_.write(r);
  at_start_ = t;
  row_start_ = end;
  ++rows_;
}

void SliceCsvWriter::row_end(uint64_t end) {
  const int issued = probes_->planes_issued();
  // The last plane's row waits for the end of the frame.
  if (issued < probes_->planes * probes_->sections) {
    write_row(end);
    row_section_ = probes_->section();
  }
  issued_ = issued;
}

void SliceCsvWriter::finish(uint64_t cycles) {
  issued_ = probes_->planes * probes_->sections - 1;
  write_row(cycles);
  stream_.write("# total: " + std::to_string(cycles) + " cycles in " + std::to_string(rows_) + " rows\n");
}

}  // namespace vpsim
