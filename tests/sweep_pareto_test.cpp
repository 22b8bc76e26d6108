// The Pareto front of a sweep (tools/sweep/pareto.h): hand-made points whose
// front is known, and the table's `pareto` column (the sweep file's
// [objectives]: tests/sweep_test.cpp).
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/sweep/pareto.h"
#include "tools/sweep/sweep_table.h"

namespace {

using namespace vpsim::sweep;
using Points = std::vector<std::optional<std::vector<double>>>;
using nlohmann::json;

std::vector<bool> front(const Points& p, size_t n_max) { return pareto_front(p, n_max); }

TEST(ParetoFront, TwoObjectivesMaximiseOneMinimiseTheOther) {
  // (fps, sram): a=(10,100) b=(20,200) c=(15,300) dominated by b; d=(5,50); e=(10,150) dominated by a.
  const Points p = {{{10, 100}}, {{20, 200}}, {{15, 300}}, {{5, 50}}, {{10, 150}}};
  EXPECT_EQ(front(p, 1), (std::vector<bool>{true, true, false, true, false}));
}

TEST(ParetoFront, DuplicatesAndTiesAreAllOnTheFront) {
  // Two equal points: neither dominates the other. A point equal in one
  // objective and worse in the other is dominated.
  const Points p = {{{10, 100}}, {{10, 100}}, {{10, 120}}, {{12, 100}}};
  EXPECT_EQ(front(p, 1), (std::vector<bool>{false, false, false, true}));
  const Points q = {{{10, 100}}, {{10, 100}}, {{10, 120}}, {{8, 90}}};
  EXPECT_EQ(front(q, 1), (std::vector<bool>{true, true, false, true}));
}

TEST(ParetoFront, OneObjectiveKeepsTheBestAndItsTies) {
  EXPECT_EQ(front({{{3}}, {{7}}, {{7}}, {{1}}}, 1), (std::vector<bool>{false, true, true, false}));
  EXPECT_EQ(front({{{3}}, {{7}}, {{7}}, {{1}}}, 0), (std::vector<bool>{false, false, false, true}));
}

TEST(ParetoFront, UnfinishedPointsAreNeverOnItNorDominate) {
  // The point without values would not be dominated by anything if it counted.
  const Points p = {std::nullopt, {{1, 1}}, {{2, 1}}, std::nullopt};
  EXPECT_EQ(front(p, 2), (std::vector<bool>{false, false, true, false}));
  EXPECT_EQ(front({std::nullopt}, 1), (std::vector<bool>{false}));
  EXPECT_TRUE(front({}, 1).empty());
}

TEST(ParetoFront, ThreeObjectives) {
  // maximise x; minimise y, z. (5,1,9) and (5,9,1) trade off; (4,9,9) loses to both.
  const Points p = {{{5, 1, 9}}, {{5, 9, 1}}, {{4, 9, 9}}, {{6, 9, 9}}};
  EXPECT_EQ(front(p, 1), (std::vector<bool>{true, true, false, true}));
}

// The table of a plan with hand-made results: the column, refused and
// missing points off the front, a swept key as an objective.
TEST(ParetoTable, MarksTheFrontOfTheFinishedRows) {
  Plan plan;
  plan.columns = {"pipelines"};
  plan.total = 5;
  plan.objectives.maximise = {"fps"};
  plan.objectives.minimise = {"pipelines"};
  const double fps[] = {10, 20, 15, 99, 0};
  const char* status[] = {"ok", "ok", "ok", "refused", ""};
  std::map<std::string, json> results;
  for (size_t i = 0; i < 5; ++i) {
    std::string id = std::to_string(i);  // "p<i>", built in place: GCC 12's -Wrestrict misfires on "p" + to_string
    id.insert(id.begin(), 'p');
    plan.points[i] = {i, id, json::array({int(i) + 1})};
    if (*status[i]) results[id] = {{"status", status[i]}, {"metrics", {{"fps", fps[i]}}}};
  }
  std::vector<size_t> all = {0, 1, 2, 3, 4};
  const Table t = make_table(plan, all, [&](const std::string& id) -> const json* {
    auto it = results.find(id);
    return it == results.end() ? nullptr : &it->second;
  });
  std::vector<bool> marks;
  for (size_t start = 0, end; (end = t.jsonl.find('\n', start)) != std::string::npos; start = end + 1)
    marks.push_back(json::parse(t.jsonl.substr(start, end - start)).at("pareto").get<bool>());
  // (fps, P): (10,1) (20,2) (15,3): the third is beaten by the second.
  EXPECT_EQ(marks, (std::vector<bool>{true, true, false, false, false}));
  EXPECT_NE(t.csv.find(",pareto,"), std::string::npos);

  plan.objectives = {};
  EXPECT_EQ(make_table(plan, all, [](const std::string&) { return nullptr; }).csv.find("pareto"), std::string::npos);
}

}  // namespace
