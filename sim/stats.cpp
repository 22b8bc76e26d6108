#include "sim/stats.h"

#include <utility>

#include "sim/error.h"

namespace vpsim::sim {

namespace {
bool valid_name(const std::string& name) {
  if (name.empty() || name.front() == '.' || name.back() == '.') return false;
  char prev = 0;
  for (char c : name) {
    const bool word = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    if (!word && c != '.') return false;
    if (c == '.' && prev == '.') return false;
    prev = c;
  }
  return true;
}
}  // namespace

void Stats::add(Item item) {
  if (!valid_name(item.name))
    throw SimError("stats: bad name '" + item.name + "' (want dotted segments of [A-Za-z0-9_])");
  if (item.unit.empty()) throw SimError("stats: '" + item.name + "' has no unit");
  if (!names_.insert(item.name).second) throw SimError("stats: duplicate name '" + item.name + "'");
  items_.push_back(std::move(item));
}

void Stats::add_counter(std::string name, std::string unit, std::string description, const uint64_t* value) {
  if (value == nullptr) throw SimError("stats: counter '" + name + "' has no storage");
  add(Item{std::move(name), std::move(unit), std::move(description), value, {}});
}

void Stats::add_value(std::string name, std::string unit, std::string description, std::function<double()> value) {
  if (!value) throw SimError("stats: value '" + name + "' has no function");
  add(Item{std::move(name), std::move(unit), std::move(description), nullptr, std::move(value)});
}

double Stats::read(const Item& item) { return item.counter ? double(*item.counter) : item.value(); }

std::vector<Stats::Entry> Stats::snapshot() const {
  std::vector<Entry> out;
  out.reserve(items_.size());
  for (const Item& i : items_) out.push_back(Entry{i.name, i.unit, i.description, read(i)});
  return out;
}

double Stats::value(const std::string& name) const {
  for (const Item& i : items_)
    if (i.name == name) return read(i);
  throw SimError("stats: no statistic named '" + name + "'");
}

}  // namespace vpsim::sim
