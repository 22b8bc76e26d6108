// The Pareto front of a sweep: tools/sweep/pareto.h.
#include "tools/sweep/pareto.h"

#include "tools/sweep/sweep_point.h"

namespace vpsim::sweep {

std::vector<std::string> objective_columns(const std::vector<std::string>& numeric_columns) {
  std::vector<std::string> out = numeric_columns;
  for (const Metric& m : metrics())
    if (std::string(m.name) != "volume") out.push_back(m.name);  // "64x64x64": no number
  return out;
}

std::vector<bool> pareto_front(const std::vector<std::optional<std::vector<double>>>& points, size_t n_maximise) {
  // Every objective made one to maximise.
  std::vector<std::optional<std::vector<double>>> gain = points;
  for (auto& p : gain)
    if (p)
      for (size_t k = n_maximise; k < p->size(); ++k) (*p)[k] = -(*p)[k];
  const auto dominates = [](const std::vector<double>& a, const std::vector<double>& b) {
    bool better = false;
    for (size_t k = 0; k < a.size(); ++k) {
      if (a[k] < b[k]) return false;
      better = better || a[k] > b[k];
    }
    return better;
  };
  std::vector<bool> front(gain.size(), false);
  for (size_t i = 0; i < gain.size(); ++i) {
    if (!gain[i]) continue;
    front[i] = true;
    for (size_t j = 0; j < gain.size() && front[i]; ++j)
      if (j != i && gain[j] && dominates(*gain[j], *gain[i])) front[i] = false;
  }
  return front;
}

}  // namespace vpsim::sweep
