// The objectives a sweep file may name ([objectives] maximise = [...],
// minimise = [...]: columns of the table) and the Pareto front they make:
// the finished points no other finished point dominates (docs/design-space.md
// "Pareto fronts"). Apart from the table so that a test reaches the front
// with hand-made points.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace vpsim::sweep {

struct Objectives {
  std::vector<std::string> maximise, minimise;  // column names, without the unit
  bool empty() const { return maximise.empty() && minimise.empty(); }
  bool operator==(const Objectives&) const = default;
};

// The columns an objective may name: every numeric metric of the table and
// every swept key whose values are all numbers (`numeric_columns`); not the
// host-measured wall_s, which would make a merged front differ from a run's.
std::vector<std::string> objective_columns(const std::vector<std::string>& numeric_columns);

// `points[i]` is point i's value of each objective (maximised ones first, as
// `maximise` then `minimise` order them), none for a point that is not on
// the table's front whatever its values (refused, failed, missing, or a value
// the point lacks). A point is on the front when no other point is at least
// as good in every objective and better in one: ties and duplicates are all
// on it. n_maximise: how many of the values are maximised.
std::vector<bool> pareto_front(const std::vector<std::optional<std::vector<double>>>& points, size_t n_maximise);

}  // namespace vpsim::sweep
