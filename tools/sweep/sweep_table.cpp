// The plan and the table of a sweep: tools/sweep/sweep_table.h.
#include "tools/sweep/sweep_table.h"

#include <algorithm>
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

// The rows' objective values for the front: none for a row that is not
// finished ("ok") or lacks a number for one of them.
std::vector<bool> front_of(const Plan& plan, const std::vector<const PlanPoint*>& rows,
                           const std::vector<const json*>& results) {
  std::vector<std::string> names = plan.objectives.maximise;
  names.insert(names.end(), plan.objectives.minimise.begin(), plan.objectives.minimise.end());
  std::vector<std::optional<std::vector<double>>> values;
  for (size_t i = 0; i < rows.size(); ++i) {
    const json* r = results[i];
    std::optional<std::vector<double>> v;
    if (r && field(r, "status") == "ok") {
      v.emplace();
      for (const std::string& n : names) {
        const auto c = std::find(plan.columns.begin(), plan.columns.end(), n);
        const json& x = c != plan.columns.end() && size_t(c - plan.columns.begin()) < rows[i]->values.size()
                            ? rows[i]->values[size_t(c - plan.columns.begin())]
                            : field(&r->at("metrics"), n.c_str());
        if (!x.is_number() || !std::isfinite(x.get<double>())) {
          v.reset();
          break;
        }
        v->push_back(x.get<double>());
      }
    }
    values.push_back(std::move(v));
  }
  return pareto_front(values, plan.objectives.maximise.size());
}

}  // namespace

Plan make_plan(const SweepFile& sweep, const std::vector<Resolved>& points, const std::vector<size_t>& covered) {
  Plan p;
  p.sweep = sweep.path;
  p.columns = sweep.columns;
  p.total = points.size();
  p.objectives = sweep.objectives;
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
  j["objectives"] = {{"maximise", plan.objectives.maximise}, {"minimise", plan.objectives.minimise}};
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
    if (j.contains("objectives")) {
      p.objectives.maximise = j["objectives"].at("maximise").get<std::vector<std::string>>();
      p.objectives.minimise = j["objectives"].at("minimise").get<std::vector<std::string>>();
    }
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
  const bool pareto = !plan.objectives.empty();
  if (pareto) head.push_back("pareto");
  for (const char* h : {"check", "status", "error", "wall_s [s]", "vpsim_version"}) head.push_back(h);

  Table t;
  for (size_t i = 0; i < head.size(); ++i) t.csv.append(i ? "," : "").append(csv_cell(head[i]));
  t.csv += "\n";
  std::vector<PlanPoint> rows;
  std::vector<const json*> results;
  for (size_t index : indices) {
    const auto it = plan.points.find(index);
    rows.push_back(it != plan.points.end() ? it->second : PlanPoint{index, "", json::array()});
    results.push_back(rows.back().id.empty() ? nullptr : result(rows.back().id));
  }
  std::vector<const PlanPoint*> row_ptrs;
  for (const PlanPoint& p : rows) row_ptrs.push_back(&p);
  const std::vector<bool> front = pareto ? front_of(plan, row_ptrs, results) : std::vector<bool>();
  for (size_t row = 0; row < rows.size(); ++row) {
    const PlanPoint& p = rows[row];
    const json* r = results[row];
    std::vector<json> cells = {p.id, p.index};
    for (size_t c = 0; c < plan.columns.size(); ++c) cells.push_back(c < p.values.size() ? p.values[c] : json());
    const json* measured = r && r->contains("metrics") ? &r->at("metrics") : nullptr;
    for (const Metric& m : metrics()) cells.push_back(field(measured, m.name));
    if (pareto) cells.push_back(bool(front[row]));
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
