// vpsim: the command line. With tools/fps.cpp (`vpsim fps`) and
// tools/sweep/sweep_command.cpp (`vpsim sweep`), the only files that include
// CLI11 (slow to compile).
//
// Exit codes: 0 ok; 1 internal error; 2 bad input or usage (a failed write
// too: full disk, file-size limit); 3 `compare` found a difference; 128 +
// signal when ended by SIGHUP, SIGINT, SIGQUIT, SIGPIPE or SIGTERM (129, 130,
// 131, 141, 143).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <new>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "golden/volumes/builtin.h"
#include "golden/input/errors.h"
#include "golden/frame/frame.h"
#include "golden/input/quote.h"
#include "golden/raycaster.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"
#include "golden/frame/warp.h"
#include "hwmodel/chip.h"
#include "hwmodel/hw_config.h"
#include "traces/files/atomic_file.h"
#include "traces/files/output_dir.h"
#include "traces/images/image_io.h"
#include "traces/images/image_quality.h"
#include "traces/summaries/run_summary.h"
#include "traces/summaries/summary.h"
#include "tools/fps.h"
#include "tools/sweep/sweep_command.h"
#include "traces/trace_set.h"

namespace {

using namespace vpsim;
namespace fs = std::filesystem;

constexpr int kExitInternal = 1, kExitInput = 2, kExitDiffer = 3;

// --- small formatting helpers ---
std::string num(double v, int precision = 6) {
  std::ostringstream s;
  s << std::setprecision(precision) << v;
  return s.str();
}

template <typename T, size_t N>
std::string join(const std::array<T, N>& a, const char* sep, int precision = 6) {
  std::string s;
  for (size_t i = 0; i < N; ++i) s += (i ? sep : "") + num(double(a[i]), precision);
  return s;
}

// The command line as a shell would need it typed again.
std::string shell_quote(const std::string& arg) {
  const bool plain = !arg.empty() && arg.find_first_not_of(
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-+=./:,@%") == std::string::npos;
  if (plain) return arg;
  std::string q = "'";
  for (char c : arg) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string command_line(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + shell_quote(argv[i]);
  return s;
}

std::string one_line(std::string s) {
  std::replace_if(s.begin(), s.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  return s;
}

// Errors are one line on stderr, whatever the message holds: no control
// character (golden/input/quote.h), and bounded.
void print_error(const char* kind, const std::string& message) {
  std::cerr << "vpsim: " << kind << ": " << quote_input(escape_controls(message, true), 1000) << std::endl;
}

std::string rgba_text(const arith::Rgba& p) {
  return num(p.r, 9) + " " + num(p.g, 9) + " " + num(p.b, 9) + " " + num(p.a, 9);
}

// --- vpsim golden ---
struct GoldenArgs {
  std::string scene_file, volume, out;
  std::vector<std::string> params;
  int threads = 0;
};

int run_golden(const GoldenArgs& args, const std::string& command) {
  Scene scene = args.scene_file.empty() ? default_scene(args.params)
                                        : load_scene_file(args.scene_file, args.params);
  if (!args.volume.empty()) scene.volume.source = args.volume;
  // A bad or busy --out is found before a long render, not after it.
  OutputDir out_dir(args.out, std::cerr);

  const Volume volume = load_scene_volume(scene);
  const FrameSetup frame = make_frame(scene, volume);
  const GoldenResult result = render_golden(frame, volume, args.threads);
  const Image image = warp_to_image(result.base_plane, frame);

  // Everything is written at the end, as one set: an error leaves no files.
  FileSet files;
  const auto write = [&](const char* name, const auto& writer) {
    const std::string path = (fs::path(args.out) / name).string();
    files.add(path);  // before the rename: a signal right after it must still remove the file
    writer(path);
  };
  write("base_plane.exr", [&](const std::string& p) { write_exr(p, result.base_plane); });
  write("image.exr", [&](const std::string& p) { write_exr(p, image); });
  write("image.png", [&](const std::string& p) { write_png(p, image); });

  const std::string toml = "# Resolved scene (every key, with the value used) of:\n#   " + one_line(command) +
                           "\n# Render it again with: vpsim golden --scene <this file> --out DIR\n\n" +
                           scene_to_toml(scene);
  write("scene.toml", [&](const std::string& p) { write_text_atomic(p, toml); });

  GoldenRun run;
  run.command = command;
  run.scene_source = args.scene_file.empty() ? "<default>" : args.scene_file;
  run.volume = &volume;
  run.frame = &frame;
  run.stats = result.stats;
  run.threads = args.threads > 0 ? args.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  for (const std::string& p : files.paths()) run.outputs.push_back(fs::path(p).filename().string());
  run.outputs.push_back("summary.json");
  write("summary.json", [&](const std::string& p) { write_text_atomic(p, golden_summary_json(run)); });
  files.commit();
  out_dir.keep();

  const GoldenStats& s = result.stats;
  std::cout << "golden: " << image.width << "x" << image.height << " image, " << s.samples << " samples in "
            << num(s.wall_s, 3) << " s (" << num(samples_per_s(s) / 1e6, 3) << " M samples/s, " << run.threads
            << " threads) -> " << args.out << "\n";
  for (const std::string& p : files.paths()) std::cout << "  " << p << "\n";
  return 0;
}

// --- vpsim run ---
struct RunArgs {
  GoldenArgs scene;
  std::string hw = "vp500";
  std::vector<std::string> hw_params;
  bool check = false;
  TraceOptions trace;
};

// A trace path: absolute as given, relative ones inside --out (beside hw.toml).
std::string trace_path(const std::string& out, const std::string& p) {
  return p.empty() || fs::path(p).is_absolute() ? p : (fs::path(out) / p).string();
}

// The files of `vpsim run` in --out, besides the traces.
const char* const kRunOutputs[] = {"base_plane.exr", "image.exr", "image.png", "scene.toml", "hw.toml", "stats.json"};

int run_sim(const RunArgs& args, const std::string& command) {
  const GoldenArgs& sa = args.scene;
  Scene scene = sa.scene_file.empty() ? default_scene(sa.params) : load_scene_file(sa.scene_file, sa.params);
  if (!sa.volume.empty()) scene.volume.source = sa.volume;
  const hw::HwConfig config = hw::load_hw_config(args.hw, args.hw_params);
  const std::string scene_toml = "# Resolved scene of:\n#   " + one_line(command) + "\n\n" + scene_to_toml(scene);
  const std::string hw_toml = "# Resolved hardware of:\n#   " + one_line(command) + "\n" + hw::hw_config_to_toml(config);

  TraceOptions topt = args.trace;
  topt.vcd = trace_path(sa.out, topt.vcd);
  topt.timeline = trace_path(sa.out, topt.timeline);
  topt.csv = trace_path(sa.out, topt.csv);
  if (!topt.window.empty() && topt.vcd.empty() && topt.timeline.empty())
    fail_input("--trace-window " + topt.window + " needs --trace-vcd or --trace-timeline");
  topt.command = command;
  topt.hw_path = (fs::path(sa.out) / "hw.toml").string();
  topt.scene_path = (fs::path(sa.out) / "scene.toml").string();
  topt.hw_toml = hw_toml;
  topt.scene_toml = scene_toml;
  const bool tracing = !topt.vcd.empty() || !topt.timeline.empty() || !topt.csv.empty();
  std::vector<std::string> outputs;
  for (const char* name : kRunOutputs) outputs.push_back((fs::path(sa.out) / name).string());
  if (tracing) check_trace_options(topt, outputs);  // before the volume loads
  // Traces stream into --out while the run goes on; it is held from here.
  OutputDir out_dir(sa.out, std::cerr);
  const Volume volume = load_scene_volume(scene);
  const FrameSetup frame = make_frame(scene, volume, config.formats);
  std::optional<TraceSet> traces;
  if (tracing) traces.emplace(topt, std::cerr);

  const bool tty = isatty(2);
  const hw::ChipResult result = hw::simulate(
      config, frame, volume,
      [&](double f) {
        std::cerr << (tty ? "\r" : "") << "run: " << int(f * 100) << " % of the planes" << (tty ? "" : "\n")
                  << std::flush;
      },
      traces ? &*traces : nullptr);
  if (tty && result.cycles >= (uint64_t(1) << 20)) std::cerr << "\r" << std::string(30, ' ') << "\r";

  std::string check = "not checked";
  if (args.check) {
    const GoldenResult golden = render_golden(frame, volume, sa.threads);
    const ImageComparison c = compare_images(result.base_plane, golden.base_plane);
    if (c.bit_exact) {
      check = "bit-exact";
    } else {
      const int u = c.first_x, v = c.first_y;
      check = "differs: first at base-plane (" + std::to_string(u) + ", " + std::to_string(v) + "): hw " +
              rgba_text(c.first_a) + ", golden " + rgba_text(c.first_b) + "; " + std::to_string(c.differing_pixels) +
              " pixels differ";
    }
  }
  const Image image = warp_to_image(result.base_plane, frame);
  // Fixed number formats: the final image against the binary32 golden's.
  std::optional<ImageQuality> quality;
  if (!config.formats.all_binary32()) {
    const FrameSetup exact = make_frame(scene, volume);
    quality = image_quality(image, warp_to_image(render_golden(exact, volume, sa.threads).base_plane, exact));
  }

  FileSet files;
  const auto write = [&](const char* name, const auto& writer) {
    const std::string path = (fs::path(sa.out) / name).string();
    files.add(path);
    writer(path);
  };
  write("base_plane.exr", [&](const std::string& p) { write_exr(p, result.base_plane); });
  write("image.exr", [&](const std::string& p) { write_exr(p, image); });
  write("image.png", [&](const std::string& p) { write_png(p, image); });
  write("scene.toml", [&](const std::string& p) { write_text_atomic(p, scene_toml); });
  write("hw.toml", [&](const std::string& p) { write_text_atomic(p, hw_toml); });
  if (traces) traces->commit(files);
  SimRun run;
  run.command = command;
  run.scene_source = sa.scene_file.empty() ? "<default>" : sa.scene_file;
  run.hw_source = args.hw;
  run.volume = &volume;
  run.frame = &frame;
  run.config = &config;
  run.result = &result;
  run.check = check;
  run.quality = quality;
  for (const std::string& p : files.paths()) {
    const fs::path rel = fs::path(p).lexically_relative(sa.out);
    run.outputs.push_back(!rel.empty() && *rel.begin() != ".." ? rel.string() : p);
  }
  run.outputs.push_back("stats.json");
  write("stats.json", [&](const std::string& p) { write_text_atomic(p, sim_stats_json(run)); });
  files.commit();
  out_dir.keep();

  const double frame_s = double(result.cycles) / (config.clock_mhz() * 1e6);
  std::cout << "run: " << result.cycles << " cycles, " << num(frame_s * 1e3, 4) << " ms/frame, "
            << num(1.0 / frame_s, 4) << " fps at " << num(config.clock_mhz(), 4) << " MHz, "
            << num(double(result.samples) / frame_s / 1e6, 4) << " M samples/s; simulated in "
            << num(result.wall_s, 3) << " s (" << num(double(result.samples) / result.wall_s / 1e6, 3)
            << " M samples/s on the host); check: " << check;
  if (quality)
    std::cout << "; against binary32: PSNR " << num(quality->psnr_db, 4) << " dB, max " << num(quality->max_error_steps, 3)
              << " and mean " << num(quality->mean_error_steps, 3) << " 8-bit steps, "
              << num(quality->beyond_one_step * 100, 3) << " % of pixels off by more than one step";
  std::cout << " -> " << sa.out << "\n";
  for (const std::string& p : files.paths()) std::cout << "  " << p << "\n";
  return args.check && check != "bit-exact" ? kExitDiffer : 0;
}

// --- vpsim info ---
int run_info(const std::string& spec) {
  const Volume v = load_volume(spec);
  uint16_t lo = 0, hi = 0;
  if (!v.voxels.empty()) {
    const auto [mn, mx] = std::minmax_element(v.voxels.begin(), v.voxels.end());
    lo = *mn;
    hi = *mx;
  }
  std::cout << "source: " << v.source << "\n"
            << "source type: " << v.source_type << "\n"
            << "dims: " << join(v.dims, " x ") << "\n"
            << "voxels: " << v.voxel_count() << "\n"
            << "spacing: " << join(v.spacing, " x ", 9) << " mm\n"
            << "bits: " << v.bits << "\n"
            << "window: " << join(v.window, " .. ", 9) << " (source values mapped to 0 .. " << v.max_value()
            << ")\n"
            << "voxel range: " << lo << " .. " << hi << "\n"
            << "source range: " << join(v.source_range, " .. ", 9) << "\n";
  return 0;
}

// --- vpsim compare ---

int run_compare(const std::string& path_a, const std::string& path_b) {
  const Image a = read_image(path_a), b = read_image(path_b);
  const ImageComparison c = compare_images(a, b);
  if (!c.same_size)
    fail_input("images differ in size: " + quote_input(path_a) + " is " + std::to_string(a.width) + "x" +
               std::to_string(a.height) + ", " + quote_input(path_b) + " is " + std::to_string(b.width) + "x" +
               std::to_string(b.height));
  if (c.bit_exact) {
    std::cout << "bit-exact\n";
    return 0;
  }
  const char* channel = "rgba";
  std::cout << "differ: " << c.differing_pixels << " of " << a.pixels.size() << " pixels\n"
            << "first difference at (" << c.first_x << ", " << c.first_y << ")\n"
            << "  A " << path_a << ": " << rgba_text(c.first_a) << "\n"
            << "  B " << path_b << ": " << rgba_text(c.first_b) << "\n"
            << "PSNR: " << num(c.psnr, 4) << " dB\n"
            << "max error: " << num(c.max_error, 9) << " at (" << c.max_x << ", " << c.max_y << ") channel "
            << c.max_channel << " (" << channel[std::clamp(c.max_channel, 0, 3)] << ")\n"
            << "mean error: " << num(c.mean_error, 9) << "\n";
  const ImageQuality q = image_quality(a, b);
  std::cout << "in 8-bit steps: max " << num(q.max_error_steps, 4) << ", mean " << num(q.mean_error_steps, 4) << "; "
            << num(q.beyond_one_step * 100, 4) << " % of pixels off by more than one step\n";
  return kExitDiffer;
}

// uint64_t options: CLI11 would take "-1" as 2^64 - 1.
const CLI::Validator kWholeNumber(
    [](std::string& s) {
      uint64_t v = 0;
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      return !s.empty() && ec == std::errc() && end == s.data() + s.size()
                 ? std::string()
                 : "expected a whole number 0 .. 18446744073709551615, got '" + s + "'";
    },
    "", "WHOLE_NUMBER");

int run(int argc, char** argv) {
  CLI::App app{"vpsim: cycle-level simulator of VolumePro-style volume-raycasting hardware", "vpsim"};
  app.set_version_flag("--version", vpsim_version());
  app.require_subcommand(1);
  app.footer("Exit codes: 0 ok, 1 internal error, 2 bad input or a failed write, 3 compare found a difference, "
             "128 + signal when ended by one (129 SIGHUP, 130 SIGINT, 131 SIGQUIT, 141 SIGPIPE, 143 SIGTERM).");

  GoldenArgs golden;
  CLI::App* golden_cmd = app.add_subcommand("golden", "Render a scene with the golden raycaster");
  golden_cmd->add_option("--scene", golden.scene_file, "Scene file (TOML); default: the built-in default scene")
      ->type_name("FILE");
  golden_cmd->add_option("--volume", golden.volume, "Volume file or spec; replaces volume.source (see docs/volumes.md)")
      ->type_name("SPEC");
  golden_cmd->add_option("-p,--param", golden.params, "Override a scene key, e.g. -p view.width=256 (repeatable)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false)  // one value per -p, so it never swallows other arguments
      ->check([](const std::string& kv) {
        const size_t eq = kv.find('=');
        return eq == std::string::npos || eq == 0 ? "expected KEY=VALUE, got '" + kv + "'" : std::string();
      });
  golden_cmd->add_option("--threads", golden.threads, "Host threads; 0 = all (the image is the same for any count)")
      ->type_name("N")
      ->check(CLI::Range(0, 4096));
  golden_cmd->add_option("--out", golden.out,
                         "Output directory (created): base_plane.exr, image.exr, image.png, scene.toml, summary.json")
      ->type_name("DIR")
      ->required();
  golden_cmd->footer("On any error nothing is written.");

  RunArgs runargs;
  CLI::App* run_cmd = app.add_subcommand("run", "Simulate the hardware rendering a scene, cycle by cycle");
  run_cmd->add_option("--scene", runargs.scene.scene_file, "Scene file (TOML); default: the built-in default scene")
      ->type_name("FILE");
  run_cmd->add_option("--volume", runargs.scene.volume, "Volume file or spec; replaces volume.source")->type_name("SPEC");
  run_cmd->add_option("-p,--param", runargs.scene.params, "Override a scene key (repeatable)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  run_cmd->add_option("--hw", runargs.hw, "Hardware preset (hwmodel/presets/NAME.toml) or TOML file")
      ->type_name("PRESET|FILE");
  run_cmd->add_option("-H,--hw-param", runargs.hw_params, "Override a hardware key, e.g. -H pipelines=8 (repeatable)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  run_cmd->add_flag("--check", runargs.check, "Render with the golden too and compare the base planes bit for bit");
  run_cmd->add_option("--threads", runargs.scene.threads, "Host threads of the golden check")->check(CLI::Range(0, 4096));
  run_cmd->add_option("--out", runargs.scene.out,
                      "Output directory: base_plane.exr, image.exr, image.png, scene.toml, hw.toml, stats.json")
      ->type_name("DIR")
      ->required();
  TraceOptions& tr = runargs.trace;
  CLI::Option* vcd_opt = run_cmd->add_option("--trace-vcd", tr.vcd,
                                             "VCD waveform for GTKWave (a relative path is inside --out)")
                             ->type_name("FILE")
                             ->group("Traces (docs/traces.md)");
  run_cmd->add_option("--trace-signals", tr.signals,
                      "VCD signals: comma-separated glob patterns, e.g. 'pipe0.*,voxmem.m0.*' (default: all)")
      ->type_name("PATTERNS")
      ->needs(vcd_opt)
      ->group("Traces (docs/traces.md)");
  run_cmd->add_option("--trace-window", tr.window,
                      "Cycles A:B (B exclusive; A: or :B open) of the VCD and the timeline (default: whole run)")
      ->type_name("A:B")
      ->group("Traces (docs/traces.md)");
  run_cmd->add_option("--trace-max-mb", tr.max_mb,
                      "Refuse a VCD that could exceed this many MB (it says what the whole frame would cost)")
      ->type_name("MB")
      ->check(kWholeNumber)
      ->default_val(2048)
      ->needs(vcd_opt)
      ->group("Traces (docs/traces.md)");
  CLI::Option* tl_opt = run_cmd->add_option("--trace-timeline", tr.timeline,
                                            "Perfetto / Chrome trace-event JSON (ui.perfetto.dev; relative: in --out)")
                            ->type_name("FILE")
                            ->group("Traces (docs/traces.md)");
  run_cmd->add_option("--trace-counter-period", tr.counter_period,
                      "Cycles per timeline counter sample (default 0: 1000-2000 samples over the window)")
      ->type_name("N")
      ->check(kWholeNumber)
      ->needs(tl_opt)
      ->group("Traces (docs/traces.md)");
  run_cmd->add_option("--trace-min-stall", tr.min_stall,
                      "Leave timeline stall spans shorter than N cycles out (counted in its metadata; default 1)")
      ->type_name("N")
      ->check(kWholeNumber)
      ->needs(tl_opt)
      ->group("Traces (docs/traces.md)");
  run_cmd->add_option("--trace-csv", tr.csv, "Per-plane time series CSV (relative: in --out)")
      ->type_name("FILE")
      ->group("Traces (docs/traces.md)");
  run_cmd->footer("Exit 3 if --check finds a difference. On any error nothing is written.");

  std::string info_volume;
  CLI::App* info_cmd = app.add_subcommand("info", "Describe a volume: dims, type, spacing, bits, window, ranges");
  info_cmd->add_option("VOLUME", info_volume, "Volume file or spec (builtin:NAME?key=value...)")->type_name("SPEC")->required();
  info_cmd->footer("Built-in volumes:\n" + builtin_help());

  std::string compare_a, compare_b;
  CLI::App* compare_cmd = app.add_subcommand("compare", "Compare two images bit for bit");
  compare_cmd->add_option("A", compare_a, "First image")->type_name("FILE")->required();
  compare_cmd->add_option("B", compare_b, "Second image")->type_name("FILE")->required();
  compare_cmd->footer("Prints 'bit-exact' and exits 0, or the first difference and error figures and exits 3;\n"
                      "exits 2 if an image cannot be read or the sizes differ.");

  const FpsCommand fps = add_fps_command(app);  // tools/fps.cpp
  const SweepCommand sweep = add_sweep_command(app);  // tools/sweep/sweep_command.cpp

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    print_error("error", e.what());
    return kExitInput;
  }

  if (*golden_cmd) return run_golden(golden, command_line(argc, argv));
  if (*run_cmd) return run_sim(runargs, command_line(argc, argv));
  if (*info_cmd) return run_info(info_volume);
  if (*compare_cmd) return run_compare(compare_a, compare_b);
  if (*fps.app) return fps.run(command_line(argc, argv));
  if (*sweep.app) return sweep.run(command_line(argc, argv));
  throw InternalError("no command ran");
}

}  // namespace

int main(int argc, char** argv) {
  install_cleanup_signal_handlers();
  try {
    return run(argc, argv);
  } catch (const InputError& e) {
    print_error("error", e.what());
    return kExitInput;
  } catch (const InternalError& e) {
    print_error("internal error", e.what());
    return kExitInternal;
  } catch (const std::bad_alloc&) {
    // An allocation the input sized, not caught where the size was known.
    print_error("error", "out of memory: the input asks for more memory than the host could allocate");
    return kExitInput;
  } catch (const std::exception& e) {
    print_error("internal error", e.what());
    return kExitInternal;
  }
}
