// One point of a sweep, run: tools/sweep/sweep_point.h.
#include "tools/sweep/sweep_point.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <new>
#include <string_view>

#include <unistd.h>

#include "golden/frame/frame.h"
#include "golden/frame/warp.h"
#include "golden/input/errors.h"
#include "golden/raycaster.h"
#include "hwmodel/chip.h"
#include "sim/error.h"
#include "traces/images/image_quality.h"
#include "traces/summaries/summary.h"

namespace vpsim::sweep {
namespace {

using nlohmann::json;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The statistics of a run by name.
json stats_object(const hw::ChipResult& r) {
  json s = json::object();
  for (const auto& e : r.stats) s[e.name] = e.value;
  return s;
}

// The table's metrics of a finished run, in the order of metrics(); a share
// of the cycles in per cent, as `vpsim fps` gives them. Memory figures that
// mean nothing for the ideal memory are null.
json metrics_of(const Resolved& p, const Volume& v, const FrameSetup& f, const hw::ChipResult& r, const json& st) {
  const double cycles = double(r.cycles), hz = p.config.clock_mhz() * 1e6, frame_s = cycles / hz;
  const bool ideal = p.config.memory.ideal;
  const double peak_gbs = p.config.memory.peak_bytes_per_pipeline_cycle() * hz / 1e9;
  const auto share = [&](const char* stat) { return st.at(stat).get<double>() / cycles * 100; };
  const double busy = share("interp.sequencer.busy"), starved = share("interp.sequencer.starved"),
               blocked = share("interp.sequencer.blocked"), stalled = share("interp.sequencer.stalled");
  const double gbs = st.at("voxmem.bandwidth_gbs").get<double>();
  const auto memory = [&](double x) { return ideal ? json(nullptr) : json(x); };
  const auto stat_or_zero = [&](const char* name) { return st.contains(name) ? st.at(name).get<double>() : 0.0; };
  json m = json::object();
  m["volume"] = std::to_string(v.dims[0]) + "x" + std::to_string(v.dims[1]) + "x" + std::to_string(v.dims[2]);
  m["supersampling"] = f.supersampling;
  m["pipelines"] = p.config.pipelines;
  m["clock"] = p.config.clock_mhz();
  m["cycles"] = r.cycles;
  m["frame_time"] = frame_s * 1e3;
  m["fps"] = 1 / frame_s;
  m["samples"] = r.samples;
  m["samples_per_s"] = double(r.samples) / frame_s;
  m["utilisation"] = double(r.samples) / (double(p.config.pipelines) * cycles) * 100;
  m["interp.sequencer.busy"] = busy;
  m["interp.sequencer.starved"] = starved;
  m["interp.sequencer.blocked"] = blocked;
  m["interp.sequencer.stalled"] = stalled;
  m["drain"] = 100 - busy - starved - blocked - stalled;
  m["voxmem.bandwidth_gbs"] = gbs;
  m["voxmem.peak_bandwidth"] = memory(peak_gbs);
  m["voxmem.share_of_peak"] = memory(gbs / peak_gbs * 100);
  m["voxmem.row_hit_rate"] = memory(st.at("voxmem.row_hit_rate").get<double>() * 100);
  m["onchip_sram"] = r.sram_bits;
  m["section_memory.writes"] = stat_or_zero("section_memory.writes");
  m["section_memory.reads"] = stat_or_zero("section_memory.reads");
  for (const char* q : {"quality.psnr", "quality.max_error", "quality.mean_error", "quality.beyond_one_step"})
    m[q] = nullptr;  // binary32: the golden itself
  return m;
}

// With fixed number formats, the point's final image against the binary32
// golden's, as `vpsim run` reports it (traces/images/image_quality.h).
void add_quality(json& m, const Scene& scene, const Volume& volume, const FrameSetup& frame, const hw::ChipResult& r) {
  const FrameSetup exact = make_frame(scene, volume);
  const ImageQuality q = image_quality(warp_to_image(r.base_plane, frame),
                                       warp_to_image(render_golden(exact, volume, 1).base_plane, exact));
  m["quality.psnr"] = std::isfinite(q.psnr_db) ? json(q.psnr_db) : json("inf");
  m["quality.max_error"] = q.max_error_steps;
  m["quality.mean_error"] = q.mean_error_steps;
  m["quality.beyond_one_step"] = q.beyond_one_step * 100;
}

// A test hook (docs/design-space.md): VPSIM_SWEEP_FAULT=ID:abort,
// ID:internal or ID:hang makes point ID crash, fail or never end, to show
// that the sweep records it and goes on, or stops cleanly.
void injected_fault(const std::string& id) {
  const char* f = std::getenv("VPSIM_SWEEP_FAULT");
  if (!f) return;
  const std::string_view s(f);
  if (s == id + ":abort") std::abort();
  if (s == id + ":internal") throw InternalError("injected by VPSIM_SWEEP_FAULT");
  if (s == id + ":hang")
    for (;;) ::pause();
}

}  // namespace

const std::vector<Metric>& metrics() {
  static const std::vector<Metric> kMetrics = {
      {"volume", "voxels"},
      {"supersampling", "x"},
      {"pipelines", "pipelines"},
      {"clock", "MHz"},
      {"cycles", "cycles"},
      {"frame_time", "ms"},
      {"fps", "frames/s"},
      {"samples", "samples"},
      {"samples_per_s", "samples/s"},
      {"utilisation", "%"},
      {"interp.sequencer.busy", "%"},
      {"interp.sequencer.starved", "%"},
      {"interp.sequencer.blocked", "%"},
      {"interp.sequencer.stalled", "%"},
      {"drain", "%"},
      {"voxmem.bandwidth_gbs", "GB/s"},
      {"voxmem.peak_bandwidth", "GB/s"},
      {"voxmem.share_of_peak", "%"},
      {"voxmem.row_hit_rate", "%"},
      {"onchip_sram", "bits"},
      {"section_memory.writes", "ray states"},
      {"section_memory.reads", "ray states"},
      {"quality.psnr", "dB"},
      {"quality.max_error", "8-bit steps"},
      {"quality.mean_error", "8-bit steps"},
      {"quality.beyond_one_step", "%"},
  };
  return kMetrics;
}

const Volume& VolumeCache::get(const Scene& scene) {
  for (auto& [section, volume] : volumes_)
    if (section == scene.volume) return *volume;
  if (volumes_.size() >= 4) volumes_.clear();  // a long volume axis: the memory of a few at a time
  auto v = std::make_unique<Volume>(load_scene_volume(scene));
  volumes_.emplace_back(scene.volume, std::move(v));
  return *volumes_.back().second;
}

json point_result(const Resolved& p, const std::string& status, const std::string& error, double wall_s) {
  return {{"id", p.id},        {"status", status},     {"error", error},
          {"check", "not checked"}, {"wall_s", wall_s}, {"vpsim_version", vpsim_version()},
          {"metrics", json::object()}, {"stats", json::object()}};
}

json run_point(const Resolved& p, VolumeCache& volumes) {
  const auto t0 = std::chrono::steady_clock::now();
  if (p.refused) return point_result(p, "refused", *p.refused, 0);
  try {
    const Volume& volume = volumes.get(p.scene);
    const FrameSetup frame = make_frame(p.scene, volume, p.config.formats);
    injected_fault(p.id);
    const hw::ChipResult r = hw::simulate(p.config, frame, volume);
    json out = point_result(p, "ok", "", 0);
    out["stats"] = stats_object(r);
    out["metrics"] = metrics_of(p, volume, frame, r, out["stats"]);
    if (!p.config.formats.all_binary32()) add_quality(out["metrics"], p.scene, volume, frame, r);
    out["simulate_s"] = r.wall_s;  // of wall_s, the simulation's own; the rest is the point's overhead
    out["wall_s"] = seconds_since(t0);
    return out;
  } catch (const InputError& e) {  // hw::ConfigError too: the model cannot run this point
    return point_result(p, "refused", e.what(), seconds_since(t0));
  } catch (const sim::SimError& e) {
    return point_result(p, "failed", std::string("simulation stopped: ") + e.what(), seconds_since(t0));
  } catch (const std::bad_alloc&) {
    return point_result(p, "failed", "out of memory", seconds_since(t0));
  } catch (const std::exception& e) {
    return point_result(p, "failed", std::string("internal error: ") + e.what(), seconds_since(t0));
  }
}

}  // namespace vpsim::sweep
