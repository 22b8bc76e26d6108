// The plan and the table of a sweep: tools/sweep/sweep_table.h.
#include "tools/sweep/sweep_table.h"

#include <cmath>
#include <filesystem>

#include "golden/input/errors.h"
#include "golden/input/input_file.h"
#include "golden/input/quote.h"
#include "tools/sweep/sweep_point.h"

namespace vpsim::sweep {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json value_json(const Value& v) {
  switch (v.kind) {
    case Value::Kind::Integer:
      return std::stoll(v.toml);
    case Value::Kind::Float: {
      const double d = std::stod(v.toml);
      return std::isfinite(d) ? json(d) : json(v.toml);
    }
    case Value::Kind::Boolean:
      return v.toml == "true";
    case Value::Kind::String:
    case Value::Kind::Array:
      return v.plain;
  }
  return v.plain;
}

std::string csv_cell(const json& v) {
  std::string s = v.is_null() ? std::string() : v.is_string() ? v.get<std::string>() : v.dump();
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

const json& field(const json* r, const char* key) {
  static const json kNull;
  return r && r->contains(key) ? (*r)[key] : kNull;
}

}  // namespace

Plan make_plan(const SweepFile& sweep, const std::vector<Resolved>& points, const std::vector<size_t>& covered) {
  Plan p;
  p.sweep = sweep.path;
  p.columns = sweep.columns;
  p.total = points.size();
  std::vector<PlanPoint> all;
  std::string whole = json(p.columns).dump();
  for (const Resolved& r : points) {
    PlanPoint q{r.point.index, r.id, json::array()};
    for (const Value* v : r.point.values) q.values.push_back(value_json(*v));
    whole += "\n" + q.id + " " + q.values.dump();
    all.push_back(std::move(q));
  }
  p.hash = short_hash(whole);
  for (size_t i : covered) p.points.emplace(i, all.at(i));
  return p;
}

std::string plan_json(const Plan& plan) {
  json j;
  j["sweep"] = plan.sweep;
  j["columns"] = plan.columns;
  j["total"] = plan.total;
  j["hash"] = plan.hash;
  json pts = json::array();
  for (const auto& [i, p] : plan.points) pts.push_back({{"index", p.index}, {"id", p.id}, {"values", p.values}});
  j["points"] = pts;
  return j.dump(1) + "\n";
}

Plan read_plan(const std::string& dir) {
  const std::string path = (fs::path(dir) / "sweep.json").string();
  const std::string text = read_input_file(path, path, kMaxTextFileBytes * 4, "sweep plans");
  Plan p;
  try {
    const json j = json::parse(text);
    p.sweep = j.at("sweep").get<std::string>();
    p.columns = j.at("columns").get<std::vector<std::string>>();
    p.total = j.at("total").get<size_t>();
    p.hash = j.at("hash").get<std::string>();
    for (const json& q : j.at("points")) {
      PlanPoint x{q.at("index").get<size_t>(), q.at("id").get<std::string>(), q.at("values")};
      if (!x.values.is_array() || x.values.size() != p.columns.size() || x.index >= p.total ||
          !p.points.emplace(x.index, x).second)
        fail_input(quote_input(path) + ": point " + std::to_string(x.index) + " does not match the plan");
    }
  } catch (const json::exception& e) {
    fail_input(quote_input(path) + ": not a sweep plan written by vpsim sweep: " + e.what());
  }
  return p;
}

std::string point_path(const std::string& dir, const std::string& id) {
  return (fs::path(dir) / "points" / (id + ".json")).string();
}

std::optional<json> read_point(const std::string& dir, const std::string& id) {
  const std::string path = point_path(dir, id);
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  try {
    json j = json::parse(read_input_file(path, path, kMaxTextFileBytes, "point results"));
    if (j.is_object() && j.value("id", "") == id && j.contains("status") && j.contains("metrics")) return j;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

Table make_table(const Plan& plan, const std::vector<size_t>& indices,
                 const std::function<const json*(const std::string& id)>& result) {
  std::vector<std::string> head = {"id", "index"};
  head.insert(head.end(), plan.columns.begin(), plan.columns.end());
  for (const Metric& m : metrics()) head.push_back(std::string(m.name) + " [" + m.unit + "]");
  for (const char* h : {"check", "status", "error", "wall_s [s]", "vpsim_version"}) head.push_back(h);

  Table t;
  for (size_t i = 0; i < head.size(); ++i) t.csv.append(i ? "," : "").append(csv_cell(head[i]));
  t.csv += "\n";
  for (size_t index : indices) {
    const auto it = plan.points.find(index);
    const PlanPoint p = it != plan.points.end() ? it->second
                                                : PlanPoint{index, "", json::array()};
    const json* r = p.id.empty() ? nullptr : result(p.id);
    std::vector<json> cells = {p.id, p.index};
    for (size_t c = 0; c < plan.columns.size(); ++c) cells.push_back(c < p.values.size() ? p.values[c] : json());
    const json* measured = r && r->contains("metrics") ? &r->at("metrics") : nullptr;
    for (const Metric& m : metrics()) cells.push_back(field(measured, m.name));
    cells.push_back(field(r, "check"));
    cells.push_back(r ? field(r, "status") : json("missing"));
    for (const char* k : {"error", "wall_s", "vpsim_version"}) cells.push_back(field(r, k));
    // A JSON line keyed as the CSV's header, in its order.
    for (size_t i = 0; i < head.size(); ++i) {
      t.csv.append(i ? "," : "").append(csv_cell(cells[i]));
      t.jsonl.append(i ? "," : "{").append(json(head[i]).dump()).append(":").append(cells[i].dump());
    }
    t.csv += "\n";
    t.jsonl += "}\n";
  }
  return t;
}

}  // namespace vpsim::sweep
