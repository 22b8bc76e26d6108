#include "traces/summaries/summary.h"

#include <unistd.h>

#include <chrono>
#include <climits>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

namespace vpsim {
namespace {

using json = nlohmann::ordered_json;  // keys in the order written: command first

std::string hostname() {
  char name[HOST_NAME_MAX + 1] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) != 0) continue;
    const size_t colon = line.find(':');
    if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
  }
  return "unknown";
}

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace

const char* vpsim_version() { return VPSIM_VERSION; }

double samples_per_s(const GoldenStats& stats) {
  return stats.wall_s > 0 ? double(stats.samples) / stats.wall_s : 0.0;
}

std::string golden_summary_json(const GoldenRun& run) {
  const Volume& v = *run.volume;
  const FrameSetup& f = *run.frame;
  const GoldenStats& s = run.stats;

  json j;
  j["command"] = run.command;
  j["vpsim_version"] = vpsim_version();
  j["scene"] = {{"source", run.scene_source}, {"resolved", "scene.toml"}};
  j["volume"] = {
      {"source", v.source},       {"source_type", v.source_type},
      {"dims", v.dims},           {"spacing_mm", v.spacing},
      {"bits", v.bits},           {"window", v.window},
      {"source_range", v.source_range},
  };
  j["frame"] = {
      {"principal_axis", std::string(1, "xyz"[f.perm[2]])},
      {"flip_k", f.flip_k},
      {"base_plane", {f.base_width, f.base_height}},
      {"planes", f.planes},
      {"supersampling", f.supersampling},
      {"sample_spacing_mm", f.sample_spacing_mm},
      {"image", {f.image_width, f.image_height}},
  };
  // Counts of the render: the same bits for the same inputs, on any host.
  j["stats"] = {{"samples", s.samples}, {"composited", s.composited}, {"rays", s.rays}};
  // Everything that depends on the machine or the moment (not reproducible):
  // a determinism check compares the summary without this object.
  j["host"] = {
      {"date_utc", utc_now()},
      {"wall_s", s.wall_s},
      {"samples_per_s", samples_per_s(s)},
      {"threads", run.threads},
      {"hostname", hostname()},
      {"cpu_model", cpu_model()},
      {"hardware_threads", std::thread::hardware_concurrency()},
  };
  j["descriptions"] = {
      {"stats.samples", "sample positions inside the volume"},
      {"stats.composited", "samples that reached compositing (not cropped or clipped away)"},
      {"stats.rays", "base-plane pixels with at least one sample"},
      {"host", "measurements and facts of this host and moment, not reproducible; every other field is"},
      {"host.date_utc", "when the summary was written, UTC"},
      {"host.wall_s", "wall-clock time of the golden render, seconds"},
      {"host.samples_per_s", "stats.samples / host.wall_s"},
      {"host.threads", "host threads the render used"},
  };
  j["outputs"] = run.outputs;
  return j.dump(2) + "\n";
}

}  // namespace vpsim
