// cadre-plan on the paper's experiments (section 5 and Figure 7), checked as invariants:
//  1. every active goal is assigned to a live agent able to pursue it (or reported unassignable
//     when nobody can);
//  2. among equally able agents the workload differs by at most one;
//  3. no assignment moves that did not need to.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cadre/reorg/plan/cli.hpp"
#include "cadre/reorg/plan/runner.hpp"

namespace cadre::reorg::plan {
namespace {

const std::string kDir = CADRE_SOURCE_DIR;

struct Loaded {
  Organization org;
  config::Team team;
  config::Scenario scenario;
};

Loaded load(const std::string& team, const std::string& scenario) {
  auto org = config::load_organization(kDir + "/config/organizations/ied.yaml");
  EXPECT_TRUE(org) << org.error().message;
  auto t = config::load_team(kDir + "/config/teams/" + team, *org);
  EXPECT_TRUE(t) << t.error().message;
  auto s = config::load_scenario(kDir + "/config/scenarios/" + scenario, *org, &*t);
  EXPECT_TRUE(s) << s.error().message;
  return {*org, *t, *s};
}

// The best potential an agent has for a goal, over the roles.
Score best_potential(const Organization& org, const Agent& a, const GoalClassId& cls) {
  Score best = 0;
  for (const Role* r : org.roles_for(cls)) best = std::max(best, org.potential(a, *r, cls));
  return best;
}

// Checks invariants 1 and 2 on the state after a step; returns the number of problems found.
void expect_invariants(const ControlComponent& cc, const std::string& where) {
  const Organization& org = cc.organization();
  std::map<AgentId, int> load;
  for (const auto& [id, rec] : cc.agents()) {
    if (rec.available()) load[id] = 0;
  }
  for (const auto& a : cc.assignments()) ++load[a.agent];
  const std::vector<GoalId> active = cc.goals().active_leaves();
  for (GoalId g : active) {
    const GoalInstance* goal = cc.goals().find(g);
    auto it = std::find_if(cc.assignments().begin(), cc.assignments().end(), [&](const Assignment& a) { return a.goal == g; });
    bool someone_able = false;
    for (const auto& [id, rec] : cc.agents()) {
      if (rec.available() && best_potential(org, rec.agent, goal->cls) > 0) someone_able = true;
    }
    if (it == cc.assignments().end()) {
      EXPECT_FALSE(someone_able) << where << ": goal " << g.value << " is unassigned though an agent could pursue it";
      continue;
    }
    const AgentRecord& rec = cc.agents().at(it->agent);
    EXPECT_TRUE(rec.available()) << where << ": goal " << g.value << " assigned to unavailable " << it->agent.value();
    const Score p = best_potential(org, rec.agent, goal->cls);
    EXPECT_GT(p, 0) << where;
    EXPECT_EQ(it->potential, p) << where << ": goal " << g.value << " not with the agent's best role";
    for (const auto& [other, other_load] : load) {
      if (other == it->agent) continue;
      if (best_potential(org, cc.agents().at(other).agent, goal->cls) != p) continue;
      EXPECT_LE(load[it->agent], other_load + 1)
          << where << ": " << it->agent.value() << " has " << load[it->agent] << " goals, equally able "
          << other.value() << " has " << other_load;
    }
  }
}

// Invariant 3: an assignment whose agent is still available and whose goal is still active stays.
void expect_no_needless_moves(const std::vector<Assignment>& before, const ControlComponent& cc, const std::string& where) {
  const std::vector<GoalId> active = cc.goals().active_leaves();
  for (const auto& a : before) {
    const bool goal_active = std::find(active.begin(), active.end(), a.goal) != active.end();
    const bool agent_ok = cc.agents().at(a.agent).available();
    if (!goal_active || !agent_ok) continue;
    EXPECT_NE(std::find(cc.assignments().begin(), cc.assignments().end(), a), cc.assignments().end())
        << where << ": " << a.agent.value() << "'s goal " << a.goal.value << " moved without need";
  }
}

std::map<std::string, std::set<std::string>> areas_by_agent(const ControlComponent& cc) {
  std::map<std::string, std::set<std::string>> out;
  for (const auto& a : cc.assignments()) {
    const GoalInstance* g = cc.goals().find(a.goal);
    if (g->cls.value() == "PatrolArea") out[a.agent.value()].insert(std::get<std::string>(g->params.at("area_id")));
  }
  return out;
}

// Runs every step, checking the invariants after each.
void run_checked(ScenarioRunner& run, const config::Scenario& s, std::size_t steps = SIZE_MAX) {
  ASSERT_TRUE(run.start());
  expect_invariants(run.control(), "start");
  for (std::size_t i = 0; i < std::min(steps, s.steps.size()); ++i) {
    const auto before = run.control().assignments();
    auto r = run.step(s.steps[i]);
    ASSERT_TRUE(r) << r.error().message;
    const std::string where = "step " + std::to_string(r->step) + " (" + r->label + ")";
    expect_invariants(run.control(), where);
    expect_no_needless_moves(before, run.control(), where);
  }
}

TEST(PaperLabRun, FiveAreasAreSharedTwoTwoOneThenFollowTheSurvivors) {
  Loaded l = load("lab.yaml", "lab-run.yaml");
  ScenarioRunner run{l.org, l.team};
  const std::size_t patrol_steps = 7;  // monitor, A..E, divide achieved
  run_checked(run, l.scenario, patrol_steps);
  auto areas = areas_by_agent(run.control());
  std::vector<std::size_t> sizes;
  for (const auto& [agent, set] : areas) sizes.push_back(set.size());
  std::sort(sizes.begin(), sizes.end());
  EXPECT_EQ(sizes, (std::vector<std::size_t>{1, 2, 2}));
  EXPECT_FALSE(areas.contains("laptop"));  // a laptop cannot move

  // Robot 1 is disabled: its areas go to robots 2 and 3; their own areas stay.
  auto before = areas;
  ASSERT_TRUE(run.step(l.scenario.steps[patrol_steps]));
  areas = areas_by_agent(run.control());
  EXPECT_FALSE(areas.contains("patroller-1"));
  for (const auto& id : before["patroller-2"]) EXPECT_TRUE(areas["patroller-2"].contains(id));
  for (const auto& id : before["patroller-3"]) EXPECT_TRUE(areas["patroller-3"].contains(id));
  EXPECT_EQ(areas["patroller-2"].size() + areas["patroller-3"].size(), 5u);
  expect_invariants(run.control(), "robot 1 disabled");

  // Robot 2 is disabled: robot 3 patrols all five areas.
  ASSERT_TRUE(run.step(l.scenario.steps[patrol_steps + 1]));
  areas = areas_by_agent(run.control());
  EXPECT_EQ(areas["patroller-3"], (std::set<std::string>{"A", "B", "C", "D", "E"}));
  EXPECT_TRUE(run.control().unassignable().empty());
}

TEST(PaperFigure7, ElevenAreasFollowTheFailuresOfPatrollers3Then246) {
  Loaded l = load("sim11.yaml", "figure7.yaml");
  ScenarioRunner run{l.org, l.team};
  run_checked(run, l.scenario);
  // After Patrollers 2, 3, 4 and 6 failed: all 11 areas are patrolled by the 7 survivors.
  auto areas = areas_by_agent(run.control());
  std::size_t total = 0;
  for (const auto& [agent, set] : areas) total += set.size();
  EXPECT_EQ(total, 11u);
  for (const char* dead : {"patroller-2", "patroller-3", "patroller-4", "patroller-6"}) EXPECT_FALSE(areas.contains(dead));
  EXPECT_TRUE(run.control().unassignable().empty());
  // Figure 7(a): before any failure, the 13 assignments are 11 patrols, UI and divider.
}

TEST(PaperFigure7, BeforeAnyFailureThereAreThirteenAssignments) {
  Loaded l = load("sim11.yaml", "figure7.yaml");
  ScenarioRunner run{l.org, l.team};
  run_checked(run, l.scenario, 12);  // monitor + 11 patrol events
  EXPECT_EQ(run.control().assignments().size(), 13u);
  const auto& a = run.control().assignments();
  const bool defuser_interacts = std::any_of(a.begin(), a.end(), [&](const Assignment& x) {
    return x.agent.value() == "defuser-1" && x.role.value() == "UserInteraction";
  });
  EXPECT_TRUE(defuser_interacts);  // the only agent with a User Interface
}

// The paper's "hundreds of combinations": remove every subset of up to three agents of sim11
// (11 + 55 + 165 = 231 subsets), one at a time, checking the invariants after each loss.
TEST(PaperFigure7, EverySubsetOfUpToThreeLostAgentsKeepsTheInvariants) {
  Loaded l = load("sim11.yaml", "figure7.yaml");
  std::vector<AgentId> ids;
  for (const auto& a : l.team.agents) ids.push_back(a.id);
  ASSERT_EQ(ids.size(), 11u);
  std::vector<std::vector<std::size_t>> subsets;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    subsets.push_back({i});
    for (std::size_t j = i + 1; j < ids.size(); ++j) {
      subsets.push_back({i, j});
      for (std::size_t k = j + 1; k < ids.size(); ++k) subsets.push_back({i, j, k});
    }
  }
  ASSERT_EQ(subsets.size(), 231u);
  for (const auto& subset : subsets) {
    ScenarioRunner run{l.org, l.team};
    run_checked(run, l.scenario, 12);
    std::string where = "lost";
    for (std::size_t idx : subset) {
      const auto before = run.control().assignments();
      config::ScenarioStep lost;
      lost.kind = config::ScenarioStep::Kind::kAgentLost;
      lost.agent = ids[idx];
      ASSERT_TRUE(run.step(lost));
      where += " " + ids[idx].value();
      expect_invariants(run.control(), where);
      expect_no_needless_moves(before, run.control(), where);
    }
    // Losing defuser-1 (the only laptop) leaves the user-interaction goals unassignable, and
    // cadre reports them; otherwise everything is assigned.
    const bool lost_laptop = std::any_of(subset.begin(), subset.end(), [&](std::size_t i) { return ids[i].value() == "defuser-1"; });
    EXPECT_EQ(run.control().unassignable().empty(), !lost_laptop) << where;
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(SecondOrganization, WildfireRunUsesNegativeTriggerOrDecompositionAndPrecedence) {
  auto org = config::load_organization(kDir + "/config/organizations/wildfire.yaml");
  ASSERT_TRUE(org) << org.error().message;
  auto team = config::load_team(kDir + "/config/teams/wildfire.yaml", *org);
  ASSERT_TRUE(team) << team.error().message;
  auto s = config::load_scenario(kDir + "/config/scenarios/wildfire.yaml", *org, &*team);
  ASSERT_TRUE(s) << s.error().message;
  ScenarioRunner run{*org, *team};
  ASSERT_TRUE(run.start());
  auto state_of = [&](const std::string& cls) {
    for (const auto& [id, g] : run.control().goals().instances()) {
      if (g.cls.value() == cls) return g.state;
    }
    return GoalState::kRemoved;
  };
  for (std::size_t i = 0; i < s->steps.size(); ++i) {
    auto r = run.step(s->steps[i]);
    ASSERT_TRUE(r) << r.error().message;
    expect_invariants(run.control(), "wildfire step " + std::to_string(i + 1));
    if (s->steps[i].kind == config::ScenarioStep::Kind::kEvent && s->steps[i].event.value() == "fire_confirmed") {
      EXPECT_EQ(state_of("DropRetardant"), GoalState::kTriggered);  // waits for the perimeter
    }
  }
  std::size_t removed = 0;
  for (const auto& [id, g] : run.control().goals().instances()) removed += g.state == GoalState::kRemoved ? 1u : 0u;
  EXPECT_EQ(removed, 1u);  // the withdrawn south sector
  EXPECT_EQ(state_of("ConfirmFire"), GoalState::kAchieved);  // OR: the thermal check settled it
  EXPECT_EQ(state_of("VisualCheck"), GoalState::kObviated);
  EXPECT_EQ(state_of("DropRetardant"), GoalState::kActive);
}

// --- the command line ------------------------------------------------------------------------

std::string slurp(std::FILE* f) {
  std::rewind(f);
  std::string s;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  return s;
}

struct Captured {
  int rc;
  std::string out, err;
};

Captured run_cli(const PlanOptions& o) {
  std::FILE* out = std::tmpfile();
  std::FILE* err = std::tmpfile();
  const int rc = run_plan(o, out, err);
  Captured c{rc, slurp(out), slurp(err)};
  std::fclose(out);
  std::fclose(err);
  return c;
}

TEST(CadrePlanCli, JsonLinesHaveTheDocumentedFieldsForEveryStep) {
  PlanOptions o{kDir + "/config/organizations/ied.yaml", kDir + "/config/teams/lab.yaml",
                kDir + "/config/scenarios/lab-run.yaml", true};
  Captured c = run_cli(o);
  ASSERT_EQ(c.rc, 0) << c.err;
  std::istringstream lines{c.out};
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    auto j = nlohmann::json::parse(line);
    for (const char* key : {"step", "event", "goals", "assignments", "oaf", "unassigned"}) {
      EXPECT_TRUE(j.contains(key)) << key;
    }
    EXPECT_EQ(j["step"], n);
    for (const auto& g : j["goals"]) {
      for (const char* key : {"id", "class", "params", "state", "parent"}) EXPECT_TRUE(g.contains(key)) << key;
    }
    for (const auto& a : j["assignments"]) {
      for (const char* key : {"agent", "role", "goal", "potential"}) EXPECT_TRUE(a.contains(key)) << key;
    }
    ++n;
  }
  EXPECT_EQ(n, 10);  // start + 9 steps
}

TEST(CadrePlanCli, TextOutputShowsTheGoalTreeAndFigure7StyleAssignments) {
  PlanOptions o{kDir + "/config/organizations/ied.yaml", kDir + "/config/teams/lab.yaml", "", false};
  Captured c = run_cli(o);
  ASSERT_EQ(c.rc, 0) << c.err;
  EXPECT_NE(c.out.find("=== step 0: initial trigger"), std::string::npos);
  EXPECT_NE(c.out.find("MonitorIEDs()"), std::string::npos);
  EXPECT_NE(c.out.find("<A: laptop, R: UserInteraction, G: InteractWithUser() #2>"), std::string::npos);
  EXPECT_NE(c.out.find("oaf 1.000000"), std::string::npos);
}

TEST(CadrePlanCli, BadFileExitsWithTwoAndNamesTheFile) {
  const std::string path = ::testing::TempDir() + "/bad-org.yaml";
  std::ofstream{path} << "organization: x\nroles: [ {id: R, requires: [Nope]} ]\n";
  PlanOptions o{path, kDir + "/config/teams/lab.yaml", ""};
  Captured c = run_cli(o);
  EXPECT_EQ(c.rc, 2);
  EXPECT_NE(c.err.find("bad-org.yaml:"), std::string::npos) << c.err;
  PlanOptions missing{kDir + "/config/organizations/none.yaml", kDir + "/config/teams/lab.yaml", ""};
  EXPECT_EQ(run_cli(missing).rc, 2);
}

TEST(CadrePlanCli, RejectedStepExitsWithOneAndNamesTheStep) {
  const std::string path = ::testing::TempDir() + "/bad-step.yaml";
  std::ofstream{path} << "scenario: s\nsteps:\n  - {achieved: {class: DivideArea}}\n";
  PlanOptions o{kDir + "/config/organizations/ied.yaml", kDir + "/config/teams/lab.yaml", path};
  Captured c = run_cli(o);
  EXPECT_EQ(c.rc, 1);
  EXPECT_NE(c.err.find("bad-step.yaml:3:"), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("no live DivideArea goal"), std::string::npos) << c.err;
}

}  // namespace
}  // namespace cadre::reorg::plan
