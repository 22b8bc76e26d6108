// The plan of a sweep (DIR/sweep.json: the points a run in DIR covers, each
// with its index, id and swept values, and a hash of the whole sweep's) and
// its table (DIR/results.csv, DIR/results.jsonl): one row per
// point, the same from one run, from shards merged, or from single points
// merged (docs/design-space.md "The table").
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/sweep/sweep_file.h"

namespace vpsim::sweep {

struct PlanPoint {
  size_t index = 0;
  std::string id;
  nlohmann::json values;  // an array: the value of each column
};

struct Plan {
  std::string sweep;                 // the sweep file, as given
  std::vector<std::string> columns;  // the swept keys
  size_t total = 0;                  // points of the whole sweep
  std::string hash;                  // of every point's id and values: the same sweep
  Objectives objectives;             // of the Pareto front; none: the table has no pareto column
  std::map<size_t, PlanPoint> points;  // those covered (a shard's, --only's, or all), by index
};

// The plan of `covered` (indices into `points`, every point of `sweep`).
Plan make_plan(const SweepFile& sweep, const std::vector<Resolved>& points, const std::vector<size_t>& covered);
std::string plan_json(const Plan& plan);
// DIR/sweep.json; InputError naming it when missing or not a plan.
Plan read_plan(const std::string& dir);

// DIR/points/<id>.json.
std::string point_path(const std::string& dir, const std::string& id);
// The result in DIR/points/<id>.json; none when absent or not a whole result
// (then the point runs again).
std::optional<nlohmann::json> read_point(const std::string& dir, const std::string& id);

struct Table {
  std::string csv, jsonl;
};
// The rows of the points `indices` of `plan`, in that order; `result(id)`
// is a point's result, null when there is none (the row says "missing"; a
// point the plan does not cover has its index alone). With objectives, a
// `pareto` column marks the rows on the front of these rows' finished points.
Table make_table(const Plan& plan, const std::vector<size_t>& indices,
                 const std::function<const nlohmann::json*(const std::string& id)>& result);

}  // namespace vpsim::sweep
