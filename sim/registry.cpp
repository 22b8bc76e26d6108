#include "sim/registry.h"

#include <algorithm>

namespace vpsim::sim {

void Registry::add_component(std::string kind, const std::string& name, std::function<std::string()> describe) {
  if (name.empty()) throw SimError("registry: a " + kind + " has no name");
  if (!names_.insert(name).second) throw SimError("registry: duplicate component name '" + name + "'");
  components_.push_back(Component{std::move(kind), name, std::move(describe)});
}

std::string Registry::dump() const {
  size_t width = 0;
  for (const Component& c : components_) width = std::max(width, c.name.size());
  std::string out;
  for (const Component& c : components_) {
    out += "  " + c.kind + std::string(c.kind.size() < 6 ? 6 - c.kind.size() : 1, ' ') + c.name +
           std::string(width - c.name.size() + 2, ' ') + c.describe() + "\n";
  }
  return out;
}

}  // namespace vpsim::sim
