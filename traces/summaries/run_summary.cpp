#include "traces/summaries/run_summary.h"

#include <nlohmann/json.hpp>

#include <cmath>

namespace vpsim {

std::string sim_stats_json(const SimRun& run) {
  using nlohmann::json;
  const hw::ChipResult& r = *run.result;
  const double clock_hz = run.config->clock_mhz() * 1e6;
  const double frame_s = double(r.cycles) / clock_hz;
  json j;
  j["command"] = run.command;
  j["scene"] = {{"source", run.scene_source}, {"resolved", "scene.toml"}};
  j["hardware"] = {{"source", run.hw_source}, {"resolved", "hw.toml"}};
  j["volume"] = {{"source", run.volume->source}, {"dims", run.volume->dims}, {"bits", run.volume->bits},
                 {"spacing_mm", run.volume->spacing}};
  j["frame"] = {{"principal_axis", std::string(1, "xyz"[run.frame->perm[2]])},
                {"base_plane", {run.frame->base_width, run.frame->base_height}},
                {"planes", run.frame->planes},
                {"supersampling", run.frame->supersampling}};
  j["check"] = run.check;
  json head = json::object();
  auto put = [&](const char* name, double value, const char* unit, const char* what) {
    head[name] = {{"value", value}, {"unit", unit}, {"description", what}};
  };
  put("cycles", double(r.cycles), "cycles", "pipeline clock cycles of the frame");
  put("frame_time", frame_s, "s", "cycles at the modelled clock");
  put("fps", 1.0 / frame_s, "frames/s", "frame rate at the modelled clock");
  put("samples", double(r.samples), "samples", "samples inside the volume composited or tested");
  put("samples_per_s", double(r.samples) / frame_s, "samples/s", "at the modelled clock");
  put("clock", run.config->clock_mhz(), "MHz", "modelled pipeline clock");
  put("pipelines", run.config->pipelines, "pipelines", "");
  put("onchip_sram", double(r.sram_bits), "bits", "slice memories, FIFOs and the compositing buffer");
  if (run.quality) {
    const ImageQuality& q = *run.quality;
    json quality = json::object();
    auto qput = [&](const char* name, double value, const char* unit, const char* what) {
      quality[name] = {{"value", std::isfinite(value) ? json(value) : json("inf")}, {"unit", unit}, {"description", what}};
    };
    qput("psnr", q.psnr_db, "dB", "final image against the binary32 golden's, peak 1.0, over R, G, B, alpha");
    qput("max_error", q.max_error_steps, "8-bit steps", "largest channel error (1 step = 1/255)");
    qput("mean_error", q.mean_error_steps, "8-bit steps", "mean channel error");
    qput("beyond_one_step", q.beyond_one_step, "fraction", "pixels with a channel off by more than one 8-bit step");
    j["quality"] = quality;
  }
  j["summary"] = head;
  j["host"] = {{"wall_s", r.wall_s},
               {"simulated_cycles_per_s", double(r.cycles) / r.wall_s},
               {"simulated_samples_per_s", double(r.samples) / r.wall_s},
               {"note", "host measurements: they vary from run to run"}};
  json stats = json::array();
  for (const auto& e : r.stats)
    stats.push_back({{"name", e.name}, {"value", e.value}, {"unit", e.unit}, {"description", e.description}});
  j["stats"] = stats;
  j["outputs"] = run.outputs;
  return j.dump(2) + "\n";
}

}  // namespace vpsim
