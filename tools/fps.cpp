// vpsim fps: one scene on a set of hardware configurations (tools/fps.h).
#include "tools/fps.h"
#include "tools/fps_set.h"

#include <CLI/CLI.hpp>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "golden/volumes/builtin.h"
#include "golden/input/errors.h"
#include "golden/input/quote.h"
#include "golden/frame/frame.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"
#include "hwmodel/chip.h"
#include "hwmodel/hw_config.h"
#include "hwmodel/preset_dir.h"
#include "traces/files/atomic_file.h"
#include "traces/files/output_dir.h"
#include "traces/summaries/run_summary.h"

namespace vpsim {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// The command

struct FpsArgs {
  std::string scene_file, volume, set = "default", format = "table", out;
  std::vector<std::string> presets, params, hw_params;
};

// One entry, resolved: everything needed to simulate it.
struct Job {
  Entry entry;
  std::string hw_source;  // preset or file, with the overrides
  Scene scene;
  hw::HwConfig config;
};

// One row of the table.
struct Row {
  const Job* job = nullptr;
  std::array<int, 3> dims{};
  int supersampling = 1, pipelines = 0;
  double clock_mhz = 0;
  uint64_t cycles = 0, samples = 0, sram_bits = 0;
  double frame_s = 0, fps = 0, samples_per_s = 0, utilisation = 0;
  double busy = 0, starved = 0, blocked = 0, stalled = 0, drain = 0;  // shares of the cycles
  double gbs = 0, peak_gbs = 0, row_hit_rate = 0;
  bool ideal = false;
  const Published* published = nullptr;
  std::optional<double> fps_error, samples_error;  // model / published - 1
  double wall_s = 0;
};

double stat(const hw::ChipResult& r, const std::string& name) {
  for (const auto& e : r.stats)
    if (e.name == name) return e.value;
  throw InternalError("fps: the simulation reported no statistic " + name);
}

Row make_row(const Job& job, const Volume& volume, const FrameSetup& frame, const hw::ChipResult& r) {
  Row w;
  w.job = &job;
  w.dims = {volume.dims[0], volume.dims[1], volume.dims[2]};
  w.supersampling = frame.supersampling;
  w.pipelines = job.config.pipelines;
  w.clock_mhz = job.config.clock_mhz();
  w.cycles = r.cycles;
  w.samples = r.samples;
  w.sram_bits = r.sram_bits;
  w.frame_s = double(r.cycles) / (w.clock_mhz * 1e6);
  w.fps = 1.0 / w.frame_s;
  w.samples_per_s = double(r.samples) / w.frame_s;
  w.utilisation = double(r.samples) / (double(w.pipelines) * double(r.cycles));
  const double c = double(r.cycles);
  w.busy = stat(r, "interp.sequencer.busy") / c;
  w.starved = stat(r, "interp.sequencer.starved") / c;
  w.blocked = stat(r, "interp.sequencer.blocked") / c;
  w.stalled = stat(r, "interp.sequencer.stalled") / c;
  w.drain = 1.0 - w.busy - w.starved - w.blocked - w.stalled;
  w.ideal = job.config.memory.ideal;
  w.gbs = stat(r, "voxmem.bandwidth_gbs");
  w.peak_gbs = job.config.memory.peak_bytes_per_pipeline_cycle() * w.clock_mhz * 1e6 / 1e9;
  w.row_hit_rate = stat(r, "voxmem.row_hit_rate");
  for (const Published& p : job.entry.published)
    if (!p.dims || *p.dims == w.dims) {
      w.published = &p;
      break;
    }
  if (w.published) {
    if (w.published->fps) w.fps_error = w.fps / *w.published->fps - 1;
    if (w.published->samples_per_s) w.samples_error = w.samples_per_s / *w.published->samples_per_s - 1;
  }
  w.wall_s = r.wall_s;
  return w;
}

// --- formatting

// `significant` digits, never in exponent form (large values are rounded to integers).
std::string fmt(double v, int significant) {
  std::ostringstream s;
  if (std::fabs(v) >= std::pow(10.0, significant))
    s << std::fixed << std::setprecision(0) << v;
  else
    s << std::setprecision(significant) << v;
  return s.str();
}

std::string fixed(double v, int decimals) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << v;
  return s.str();
}

std::string exact(double v) { return fmt(v, 10); }

std::string dims_text(const std::array<int, 3>& d, bool pretty) {
  if (pretty && d[0] == d[1] && d[1] == d[2]) return std::to_string(d[0]) + "³";
  const char* x = pretty ? "×" : "x";
  return std::to_string(d[0]) + x + std::to_string(d[1]) + x + std::to_string(d[2]);
}

std::string rate_text(double samples_per_s) {
  return samples_per_s >= 1e9 ? fmt(samples_per_s / 1e9, 3) + " G/s" : fmt(samples_per_s / 1e6, 3) + " M/s";
}

std::string published_text(const Row& w) {
  if (!w.published) return "";
  std::string s;
  if (w.published->fps) s = fmt(*w.published->fps, 4) + " fps";
  if (w.published->samples_per_s) s += (s.empty() ? "" : ", ") + rate_text(*w.published->samples_per_s);
  return s + " [" + w.published->tag + "]";
}

std::string error_text(const Row& w) {
  const auto pct = [](double e) { return std::string(e >= 0 ? "+" : "") + fixed(e * 100, 1) + " %"; };
  if (w.fps_error) return pct(*w.fps_error) + " fps";
  if (w.samples_error) return pct(*w.samples_error) + " samples/s";
  return "";
}

struct Column {
  const char* head;  // table and Markdown header
  bool number;       // right-aligned
  std::string (*text)(const Row&);
};

const std::vector<Column>& columns() {
  static const std::vector<Column> kColumns = {
      {"entry", false, [](const Row& w) { return w.job->entry.name; }},
      {"volume", false, [](const Row& w) { return dims_text(w.dims, true); }},
      {"S", true, [](const Row& w) { return std::to_string(w.supersampling); }},
      {"P", true, [](const Row& w) { return std::to_string(w.pipelines); }},
      {"MHz", true, [](const Row& w) { return fmt(w.clock_mhz, 4); }},
      {"cycles", true, [](const Row& w) { return std::to_string(w.cycles); }},
      {"ms/frame", true, [](const Row& w) { return fmt(w.frame_s * 1e3, 4); }},
      {"fps", true, [](const Row& w) { return fmt(w.fps, 4); }},
      {"M samples/s", true, [](const Row& w) { return fmt(w.samples_per_s / 1e6, 4); }},
      {"util", true, [](const Row& w) { return fixed(w.utilisation * 100, 1) + " %"; }},
      {"issue", true, [](const Row& w) { return fixed(w.busy * 100, 1) + " %"; }},
      {"mem wait", true, [](const Row& w) { return fixed(w.starved * 100, 1) + " %"; }},
      {"back-pr.", true, [](const Row& w) { return fixed(w.blocked * 100, 1) + " %"; }},
      {"stall", true, [](const Row& w) { return fixed(w.stalled * 100, 1) + " %"; }},
      {"drain", true, [](const Row& w) { return fixed(w.drain * 100, 1) + " %"; }},
      {"SDRAM GB/s", true, [](const Row& w) { return fmt(w.gbs, 3); }},
      {"of peak", true, [](const Row& w) { return w.ideal ? std::string("ideal") : fixed(w.gbs / w.peak_gbs * 100, 0) + " %"; }},
      {"row hits", true, [](const Row& w) { return w.ideal ? std::string("-") : fixed(w.row_hit_rate * 100, 1) + " %"; }},
      {"SRAM Mbit", true, [](const Row& w) { return fmt(double(w.sram_bits) / 1e6, 3); }},
      {"published", false, published_text},
      {"error", true, error_text},
      {"sim s", true, [](const Row& w) { return fmt(w.wall_s, 3); }},
  };
  return kColumns;
}

// Display width of UTF-8 text (every character here is one column wide).
size_t width(const std::string& s) {
  return size_t(std::count_if(s.begin(), s.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; }));
}

std::string pad(const std::string& s, size_t w, bool right) {
  const std::string fill(w > width(s) ? w - width(s) : 0, ' ');
  return right ? fill + s : s + fill;
}

const char* kLegend =
    "util = samples / (P x cycles). issue, mem wait, back-pr., stall: shares of the frame's cycles in which the "
    "sequencer issued a group, waited for voxel slices (memory), was held by full pipelines (back-pressure), or "
    "was stalled at random (stats interp.sequencer.busy, .starved, .blocked, .stalled); drain = the rest, after "
    "its last group (the pipelines empty, the compositor flushes). SDRAM GB/s: voxel bytes delivered per second "
    "at the pipeline clock (voxmem.bandwidth_gbs, 1 GB = 1e9 B), of the modules' peak (voxmem.peak_bandwidth); "
    "row hits: READs to an open row (voxmem.row_hit_rate). SRAM: on-chip storage modelled (onchip_sram, 1 Mbit = "
    "1e6 bits). error: model / published - 1. sim s: host time of the simulation (wall_s; varies).";

std::string header_text(const FpsSet& set, const std::string& scene_source) {
  return "vpsim fps: set " + set.name + (set.description.empty() ? "" : " (" + set.description + ")") + "; scene " +
         scene_source;
}

std::string terminal_table(const std::vector<Row>& rows, const std::string& header) {
  const auto& cols = columns();
  std::vector<size_t> w(cols.size());
  for (size_t c = 0; c < cols.size(); ++c) {
    w[c] = width(cols[c].head);
    for (const Row& r : rows) w[c] = std::max(w[c], width(cols[c].text(r)));
  }
  std::string out = header + "\n\n";
  auto line = [&](auto cell) {
    std::string l;
    for (size_t c = 0; c < cols.size(); ++c) l += (c ? "  " : "") + pad(cell(c), w[c], cols[c].number);
    while (!l.empty() && l.back() == ' ') l.pop_back();
    out += l + "\n";
  };
  line([&](size_t c) { return std::string(cols[c].head); });
  line([&](size_t c) { return std::string(w[c], '-'); });
  for (const Row& r : rows) line([&](size_t c) { return cols[c].text(r); });
  // The legend, wrapped at 100 columns.
  out += "\n";
  std::istringstream words(kLegend);
  std::string word, l;
  while (words >> word) {
    if (!l.empty() && width(l) + 1 + width(word) > 100) {
      out += l + "\n";
      l.clear();
    }
    l += (l.empty() ? "" : " ") + word;
  }
  out += l + "\n";
  return out;
}

std::string md_cell(std::string s) {
  std::string o;
  for (char c : s) o += c == '|' ? std::string("\\|") : std::string(1, c);
  return o;
}

std::string markdown_table(const std::vector<Row>& rows, const std::string& header) {
  const auto& cols = columns();
  std::string out = header + "\n\n|";
  for (const Column& c : cols) out.append(" ").append(md_cell(c.head)).append(" |");
  out += "\n|";
  for (const Column& c : cols) out += c.number ? "---:|" : "---|";
  out += "\n";
  for (const Row& r : rows) {
    out += "|";
    for (const Column& c : cols) out.append(" ").append(md_cell(c.text(r))).append(" |");
    out += "\n";
  }
  out += "\n" + std::string(kLegend) + "\n";
  bool any = false;
  for (const Row& r : rows)
    if (r.published) {
      if (!any) out += "\nPublished figures (docs/sources.md):\n";
      any = true;
      out += "- " + md_cell(r.job->entry.name) + ": " + md_cell(r.published->source) + " [" + r.published->tag + "]\n";
    }
  return out;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string csv_table(const std::vector<Row>& rows) {
  // A column of one stat is named as that stat (docs/traces.md "Names"); the
  // others as stats.json's summary, or as documented in docs/hwmodel.md.
  const std::vector<std::string> head = {
      "entry",
      "hw",
      "note",
      "volume_spec",
      "volume [voxels]",
      "supersampling [x]",
      "pipelines [pipelines]",
      "clock [MHz]",
      "cycles [cycles]",
      "frame_time [ms]",
      "fps [frames/s]",
      "samples [samples]",
      "samples_per_s [samples/s]",
      "utilisation [%]",
      "interp.sequencer.busy [%]",
      "interp.sequencer.starved [%]",
      "interp.sequencer.blocked [%]",
      "interp.sequencer.stalled [%]",
      "drain [%]",
      "voxmem.bandwidth_gbs [GB/s]",
      "voxmem.peak_bandwidth [GB/s]",
      "voxmem.row_hit_rate [%]",
      "onchip_sram [bits]",
      "published_fps [frames/s]",
      "published_samples_per_s [samples/s]",
      "published_tag",
      "published_source",
      "fps_error [%]",
      "samples_per_s_error [%]",
      "wall_s [s]"};
  std::string out;
  for (size_t i = 0; i < head.size(); ++i) out.append(i ? "," : "").append(csv_field(head[i]));
  out += "\n";
  const auto opt = [](const std::optional<double>& v, double scale) { return v ? exact(*v * scale) : std::string(); };
  for (const Row& w : rows) {
    const Published* p = w.published;
    const std::vector<std::string> f = {
        w.job->entry.name, w.job->hw_source, w.job->entry.note, w.job->scene.volume.source, dims_text(w.dims, false),
        std::to_string(w.supersampling), std::to_string(w.pipelines), exact(w.clock_mhz), std::to_string(w.cycles),
        exact(w.frame_s * 1e3), exact(w.fps), std::to_string(w.samples), exact(w.samples_per_s),
        exact(w.utilisation * 100), exact(w.busy * 100), exact(w.starved * 100), exact(w.blocked * 100),
        exact(w.stalled * 100), exact(w.drain * 100), exact(w.gbs), w.ideal ? std::string() : exact(w.peak_gbs),
        w.ideal ? std::string() : exact(w.row_hit_rate * 100), std::to_string(w.sram_bits),
        p ? opt(p->fps, 1) : std::string(), p ? opt(p->samples_per_s, 1) : std::string(),
        p ? p->tag : std::string(), p ? p->source : std::string(), opt(w.fps_error, 100), opt(w.samples_error, 100),
        exact(w.wall_s)};
    for (size_t i = 0; i < f.size(); ++i) out.append(i ? "," : "").append(csv_field(f[i]));
    out += "\n";
  }
  return out;
}

std::string one_line(std::string s) {
  std::replace_if(s.begin(), s.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  return s;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += " " + x;
  return s;
}

// --- the run

int run_fps(const FpsArgs& args, const std::string& command) {
  std::error_code ec;
  // Held for the whole run, as by `vpsim run`: a second run into the same
  // directory fails at once (traces/files/output_dir.h).
  std::optional<OutputDir> out_dir;
  if (!args.out.empty()) out_dir.emplace(args.out, std::cerr);

  const FpsSet set = load_set(args.set);

  // The entries: the set's, or those --preset names (an entry's name, else a
  // hardware preset or file on its own).
  std::vector<Entry> chosen;
  if (args.presets.empty()) chosen = set.entries;
  std::set<std::string> seen;
  for (const std::string& p : args.presets) {
    auto e = std::find_if(set.entries.begin(), set.entries.end(), [&](const Entry& x) { return x.name == p; });
    Entry x;
    if (e != set.entries.end()) {
      x = *e;
    } else {
      x.name = fs::path(p).stem().string();
      x.hw = p;
      const bool file = p.find('/') != std::string::npos || p.find(".toml") != std::string::npos;
      if (!file && !fs::exists(hw::preset_dir() + "/" + p + ".toml")) {
        std::string names;
        for (const Entry& y : set.entries) names += (names.empty() ? "" : ", ") + y.name;
        fail_input("--preset " + p + ": neither an entry of " + set.path + " (" + names +
                   ") nor a hardware preset of hwmodel/presets/");
      }
      if (!valid_entry_name(x.name)) fail_input("--preset " + quote_input(p) + ": \"" + quote_input(x.name) + "\" is not usable as a file name");
    }
    if (!seen.insert(x.name).second) fail_input("--preset " + p + ": entry \"" + x.name + "\" chosen twice");
    chosen.push_back(std::move(x));
  }

  // Resolve every entry before the first simulation: a bad key fails at once.
  const bool scene_names_volume =
      !args.scene_file.empty() || std::any_of(args.params.begin(), args.params.end(), [](const std::string& p) {
        return p.rfind("volume.source=", 0) == 0;
      });
  std::vector<Job> jobs;
  for (const Entry& e : chosen) {
    Job j;
    j.entry = e;
    try {
      std::vector<std::string> scene_overrides = args.params;
      scene_overrides.insert(scene_overrides.end(), e.scene.begin(), e.scene.end());
      j.scene = args.scene_file.empty() ? default_scene(scene_overrides)
                                        : load_scene_file(args.scene_file, scene_overrides);
      if (!args.volume.empty())
        j.scene.volume.source = args.volume;
      else if (!e.volume.empty())
        j.scene.volume.source = e.volume;
      else if (!scene_names_volume && !set.volume.empty())
        j.scene.volume.source = set.volume;
      std::vector<std::string> hw_overrides = args.hw_params;
      hw_overrides.insert(hw_overrides.end(), e.hw_overrides.begin(), e.hw_overrides.end());
      const bool file = e.hw.find('/') != std::string::npos || e.hw.find(".toml") != std::string::npos;
      const std::string hw_path = file ? e.hw : hw::preset_dir() + "/" + e.hw + ".toml";
      if (!fs::is_regular_file(hw_path, ec))
        fail_input("hw: cannot read " + hw_path + " (a preset of hwmodel/presets/ or a TOML file)");
      j.config = hw::load_hw_config(e.hw, hw_overrides);
      j.hw_source = e.hw + join(hw_overrides);
    } catch (const InputError& err) {
      fail_input(set.path + ": entry \"" + e.name + "\": " + err.what());
    }
    jobs.push_back(std::move(j));
  }

  // Volumes, each loaded once, and the frames.
  std::map<std::string, Volume> volumes;
  std::vector<const Volume*> job_volume;
  std::vector<FrameSetup> frames;
  for (const Job& j : jobs) {
    const Scene::VolumeSection& v = j.scene.volume;
    std::ostringstream key;
    key << std::setprecision(17) << v.source << '\n' << v.bits << '\n' << v.max_mib;
    if (v.window) key << '\n' << (*v.window)[0] << ',' << (*v.window)[1];
    if (v.spacing) key << '\n' << (*v.spacing)[0] << ',' << (*v.spacing)[1] << ',' << (*v.spacing)[2];
    try {
      auto it = volumes.find(key.str());
      if (it == volumes.end()) it = volumes.emplace(key.str(), load_scene_volume(j.scene)).first;
      job_volume.push_back(&it->second);
      frames.push_back(make_frame(j.scene, it->second, j.config.formats));
    } catch (const InputError& err) {
      fail_input(set.path + ": entry \"" + j.entry.name + "\": " + err.what());
    }
  }

  // Simulate, one entry after the other.
  const bool tty = isatty(2);
  std::vector<hw::ChipResult> results;
  std::vector<Row> rows;
  results.reserve(jobs.size());
  for (size_t i = 0; i < jobs.size(); ++i) {
    const Job& j = jobs[i];
    const Volume& volume = *job_volume[i];
    const std::string tag = "fps: [" + std::to_string(i + 1) + "/" + std::to_string(jobs.size()) + "] " + j.entry.name;
    std::cerr << tag << ": " << j.hw_source << ", " << dims_text({volume.dims[0], volume.dims[1], volume.dims[2]}, false)
              << ", S = " << frames[i].supersampling << (tty ? "" : "\n") << std::flush;
    try {
      results.push_back(hw::simulate(j.config, frames[i], volume, [&](double f) {
        if (tty) std::cerr << "\r" << tag << ": " << int(f * 100) << " % of the planes   " << std::flush;
      }));
    } catch (const InputError& err) {
      if (tty) std::cerr << "\n";
      fail_input(set.path + ": entry \"" + j.entry.name + "\": " + err.what());
    }
    rows.push_back(make_row(j, volume, frames[i], results.back()));
    const Row& w = rows.back();
    std::cerr << (tty ? "\r" : "") << tag << ": " << w.cycles << " cycles, " << fmt(w.fps, 4) << " fps at "
              << fmt(w.clock_mhz, 4) << " MHz, " << fmt(w.samples_per_s / 1e6, 4) << " M samples/s; simulated in "
              << fmt(w.wall_s, 3) << " s" << (tty ? "          " : "") << "\n";
  }

  const std::string scene_source = args.scene_file.empty() ? "<default>" : args.scene_file;
  const std::string header = header_text(set, scene_source);
  const std::string table = terminal_table(rows, header), md = markdown_table(rows, "# " + header),
                    csv = csv_table(rows);

  if (!args.out.empty()) {
    // Everything at the end, as one set: an error leaves no files.
    FileSet files;
    const auto write = [&](const fs::path& path, const std::string& text) {
      files.add(path.string());
      write_text_atomic(path.string(), text);
    };
    const std::string cmd = one_line(command);
    write(fs::path(args.out) / "fps.txt", table);
    write(fs::path(args.out) / "fps.md", md + "\nCommand: `" + cmd + "`\n");
    write(fs::path(args.out) / "fps.csv", csv);
    for (size_t i = 0; i < jobs.size(); ++i) {
      const Job& j = jobs[i];
      const fs::path dir = fs::path(args.out) / j.entry.name;
      fs::create_directories(dir, ec);
      if (ec) fail_input("cannot create output directory " + dir.string() + ": " + ec.message());
      const auto with = [&](const std::string& what) {
        return "# Resolved " + what + " of entry \"" + j.entry.name + "\" of:\n#   " + cmd +
               "\n# Again: vpsim run --scene scene.toml --hw hw.toml --out DIR\n";
      };
      write(dir / "scene.toml", with("scene") + "\n" + scene_to_toml(j.scene));
      write(dir / "hw.toml", with("hardware") + hw::hw_config_to_toml(j.config));
      SimRun run;
      run.command = command;
      run.scene_source = scene_source;
      run.hw_source = j.hw_source;
      run.volume = job_volume[i];
      run.frame = &frames[i];
      run.config = &j.config;
      run.result = &results[i];
      run.check = "not checked";
      run.outputs = {"scene.toml", "hw.toml", "stats.json"};
      write(dir / "stats.json", sim_stats_json(run));
    }
    files.commit();
    out_dir->keep();
    for (const std::string& p : files.paths()) std::cerr << "  " << p << "\n";
  }

  std::cout << (args.format == "csv" ? csv : args.format == "markdown" ? md : table);
  return 0;
}

}  // namespace

FpsCommand add_fps_command(CLI::App& app) {
  auto args = std::make_shared<FpsArgs>();
  CLI::App* cmd = app.add_subcommand("fps", "Simulate one scene on a set of hardware configurations: frame-rate table");
  cmd->add_option("--scene", args->scene_file, "Scene file (TOML); default: the built-in default scene")->type_name("FILE");
  cmd->add_option("--volume", args->volume,
                  "Volume file or spec for every entry; default: the entry's, else the set's (256^3)")
      ->type_name("SPEC");
  cmd->add_option("--set", args->set, "Comparison set (hwmodel/presets/fps/NAME.toml) or TOML file; default: default")
      ->type_name("FILE|NAME");
  cmd->add_option("--preset", args->presets,
                  "Only this entry of the set, or a hardware preset/file on its own (repeatable, in order)")
      ->type_name("NAME")
      ->allow_extra_args(false);
  const auto key_value = [](const std::string& kv) {
    const size_t eq = kv.find('=');
    return eq == std::string::npos || eq == 0 ? "expected KEY=VALUE, got '" + kv + "'" : std::string();
  };
  cmd->add_option("-p,--param", args->params, "Override a scene key for every entry (before the entry's own)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false)
      ->check(key_value);
  cmd->add_option("-H,--hw-param", args->hw_params, "Override a hardware key for every entry (before the entry's own)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false)
      ->check(key_value);
  cmd->add_option("--format", args->format, "Table on stdout: table, markdown or csv")
      ->type_name("FORMAT")
      ->check(CLI::IsMember({"table", "markdown", "csv"}));
  cmd->add_option("--out", args->out,
                  "Also write DIR/fps.txt, fps.md, fps.csv and per entry DIR/NAME/{scene.toml,hw.toml,stats.json}")
      ->type_name("DIR");
  cmd->footer("Progress on stderr, one line per entry. On any error nothing is written.");
  return {cmd, [args](const std::string& command) { return run_fps(*args, command); }};
}

}  // namespace vpsim
