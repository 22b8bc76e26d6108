// Stats: every number a run reports, by dotted name ("pipe0.interp.busy"), each with
// a unit and a description. Units keep plain uint64_t counters as members and bump
// them directly; Stats only remembers where they are and reads them at snapshot()
// time, so counting costs one increment and no lookup.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <unordered_set>
#include <vector>

namespace vpsim::sim {

class Stats {
 public:
  struct Entry {
    std::string name, unit, description;
    double value;  // counters are exact up to 2^53
  };

  // Names: non-empty dot-separated segments of [A-Za-z0-9_]; unique; unit non-empty.
  void add_counter(std::string name, std::string unit, std::string description, const uint64_t* value);
  void add_value(std::string name, std::string unit, std::string description, std::function<double()> value);

  // Every statistic, in registration order, with its value now.
  std::vector<Entry> snapshot() const;
  // One value by name (cold; throws SimError if unknown).
  double value(const std::string& name) const;
  bool contains(const std::string& name) const { return names_.count(name) != 0; }
  size_t size() const { return items_.size(); }

 private:
  struct Item {
    std::string name, unit, description;
    const uint64_t* counter;
    std::function<double()> value;
  };
  void add(Item item);
  static double read(const Item& item);

  std::vector<Item> items_;
  std::unordered_set<std::string> names_;
};

}  // namespace vpsim::sim
