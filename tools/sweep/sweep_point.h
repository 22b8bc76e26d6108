// What one point of a sweep yields: it is run (its volume from the worker's
// cache, the frame set up, the chip simulated) into a result, a JSON object
// with its status ("ok", "refused": vpsim refuses the input, "failed": an
// internal error, a watchdog stop, a crash), the table's metrics and every
// statistic of the run. The result is what DIR/points/<id>.json holds.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "golden/volumes/volume.h"
#include "tools/sweep/sweep_file.h"

namespace vpsim::sweep {

// A metric of the table: named as the statistic it is (docs/traces.md
// "Names") or as stats.json's summary, with its unit.
struct Metric {
  const char* name;
  const char* unit;
};
const std::vector<Metric>& metrics();

// The volumes a worker has loaded, by the scene's volume section (a few at most).
class VolumeCache {
 public:
  const Volume& get(const Scene& scene);

 private:
  std::vector<std::pair<Scene::VolumeSection, std::unique_ptr<Volume>>> volumes_;
};

// The result of a point that did not run ("refused" or "failed").
nlohmann::json point_result(const Resolved& point, const std::string& status, const std::string& error,
                            double wall_s);
// Runs the point. Never throws for the point's own problems: they are its
// status and error.
nlohmann::json run_point(const Resolved& point, VolumeCache& volumes);

}  // namespace vpsim::sweep
