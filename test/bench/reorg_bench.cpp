// reorg_bench: the reorganizer on an IED-like organization (the paper's demonstration scaled
// up), and the GMoDS goal tree under many PatrolArea goals. Not a pass/fail test;
// services/reorg/README.md keeps the measured table.
//
//   taskset -c 0 build/test/bench/reorg_bench --benchmark_repetitions=7 --benchmark_report_aggregates_only=true
//   taskset -c 0 build/test/bench/reorg_bench --benchmark_filter=GoalTree
//
// Each case builds its problem once, outside the timed loop; the loop times reorganize() only
// (BM_GoalTree*: one GoalTree operation).
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include "cadre/reorg/goal_tree.hpp"
#include "cadre/reorg/reorganizer.hpp"

namespace cadre::reorg {
namespace {

const GoalClassId kPatrol{"PatrolArea"};
const GoalClassId kSearch{"SearchArea"};
const GoalClassId kInspect{"InspectObject"};
const GoalClassId kDispose{"DisposeIED"};
const GoalClassId kRelay{"RelayComms"};

Role role(const std::string& id, std::vector<std::string> caps, std::map<GoalClassId, double> achieves,
          RcfKind kind = RcfKind::kMean) {
  Role r;
  r.id = RoleId{id};
  for (auto& c : caps) r.requires_caps.emplace_back(std::move(c));
  r.achieves = std::move(achieves);
  r.rcf = kind;
  return r;
}

AgentType agent_type(const std::string& id, std::map<std::string, double> possesses) {
  AgentType t;
  t.id = AgentTypeId{id};
  for (const auto& [c, v] : possesses) t.possesses[CapabilityId{c}] = v;
  return t;
}

// 8 capabilities, 6 roles, 4 agent types, 5 leaf goal classes; defaults for the reorganization
// policies (least_workload, stability).
Organization ied_organization(std::optional<int> k, bool one_role) {
  Organization org;
  org.name = "ied-bench";
  for (const char* c :
       {"mobility", "localization", "camera", "lidar", "comms", "manipulator", "chem", "payload"}) {
    Capability cap;
    cap.id = CapabilityId{c};
    org.capabilities.push_back(cap);
  }
  org.roles.push_back(
      role("Patroller", {"mobility", "localization", "camera"}, {{kPatrol, 1.0}, {kSearch, 0.6}}));
  org.roles.push_back(role("Searcher", {"mobility", "lidar", "camera"}, {{kSearch, 1.0}, {kPatrol, 0.7}}));
  org.roles.push_back(role("Inspector", {"mobility", "camera", "chem"}, {{kInspect, 1.0}, {kSearch, 0.5}}));
  org.roles.push_back(role("Disposer", {"mobility", "manipulator"}, {{kDispose, 1.0}}, RcfKind::kMinimum));
  org.roles.push_back(role("Relay", {"comms", "mobility"}, {{kRelay, 1.0}, {kPatrol, 0.3}}));
  org.roles.push_back(
      role("Courier", {"mobility", "payload"}, {{kRelay, 0.5}, {kDispose, 0.2}}, RcfKind::kGeometricMean));
  org.agent_types.push_back(agent_type(
      "PatrolBot",
      {{"mobility", 0.9}, {"localization", 0.9}, {"camera", 0.8}, {"comms", 0.7}, {"payload", 0.3}}));
  org.agent_types.push_back(agent_type(
      "SearchBot",
      {{"mobility", 0.8}, {"localization", 0.8}, {"camera", 0.9}, {"lidar", 0.9}, {"comms", 0.6}}));
  org.agent_types.push_back(
      agent_type("InspectBot", {{"mobility", 0.7}, {"camera", 0.9}, {"chem", 0.9}, {"comms", 0.6}}));
  org.agent_types.push_back(
      agent_type("HeavyBot", {{"mobility", 0.6}, {"manipulator", 0.9}, {"payload", 0.9}, {"comms", 0.8}}));
  org.policies.assignment.max_goals_per_agent = k;
  org.policies.assignment.one_role_per_agent = one_role;
  org.policies.assignment.role_restrictions.push_back(RoleRestriction{.role = RoleId{"Disposer"},
                                                                      .only = true,
                                                                      .agents = {},
                                                                      .types = {AgentTypeId{"HeavyBot"}},
                                                                      .where = {}});
  return org;
}

// Mostly patrollers; each capability of each robot is its type's value, lowered by up to 0.3
// in steps of 0.1 (wear, calibration), so potentials take a handful of values and tie often.
std::vector<Agent> ied_team(const Organization& org, int n, std::mt19937_64& rng) {
  std::vector<Agent> team;
  team.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const int draw = static_cast<int>(rng() % 100);
    const char* type = draw < 70   ? "PatrolBot"
                       : draw < 85 ? "SearchBot"
                       : draw < 95 ? "InspectBot"
                                   : "HeavyBot";
    Agent a;
    a.id = AgentId{fmt::format("robot{:04}", i)};
    a.types = {AgentTypeId{type}};
    a.possesses = org.type_possesses(a.types);
    for (auto& [cap, v] : a.possesses) v = std::max(0.1, v - 0.1 * static_cast<double>(rng() % 4));
    team.push_back(std::move(a));
  }
  return team;
}

std::vector<GoalToAssign> ied_goals(int n, std::mt19937_64& rng) {
  std::vector<GoalToAssign> goals;
  goals.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const int draw = static_cast<int>(rng() % 100);
    const GoalClassId& cls = draw < 90   ? kPatrol
                             : draw < 95 ? kSearch
                             : draw < 98 ? kInspect
                             : draw < 99 ? kDispose
                                         : kRelay;
    Params params;
    params["at"] = Value{Point{static_cast<double>(rng() % 1000), static_cast<double>(rng() % 1000)}};
    goals.push_back(GoalToAssign{
        .id = GoalId{static_cast<std::uint64_t>(i + 1)}, .cls = cls, .params = std::move(params)});
  }
  return goals;
}

struct Case {
  Organization org;
  ReorgProblem problem;
};

// A full reorganization after 5% of the robots changed capabilities: the current assignment
// set is the optimum before the change, so stability has something to keep.
std::unique_ptr<Case> full_case(int agents, int goals, std::optional<int> k, bool one_role = false) {
  auto c = std::make_unique<Case>();
  c->org = ied_organization(k, one_role);
  std::mt19937_64 rng(42);
  c->problem.org = &c->org;
  c->problem.agents = ied_team(c->org, agents, rng);
  c->problem.goals = ied_goals(goals, rng);
  c->problem.mode = ReorgMode::kFull;
  auto before = reorganize(c->problem);
  if (!before) throw std::runtime_error(before.error().message);
  c->problem.current = before->assignments;
  for (std::size_t i = 0; i < c->problem.agents.size(); i += 20) {
    for (auto& [cap, v] : c->problem.agents[i].possesses) v = std::max(0.1, v - 0.2);
  }
  return c;
}

// One robot lost after a full solution; only its goals are placed again.
std::unique_ptr<Case> partial_case(int agents, int goals, std::optional<int> k) {
  auto c = std::make_unique<Case>();
  c->org = ied_organization(k, false);
  std::mt19937_64 rng(42);
  c->problem.org = &c->org;
  c->problem.agents = ied_team(c->org, agents, rng);
  c->problem.goals = ied_goals(goals, rng);
  auto full = reorganize(c->problem);
  if (!full) throw std::runtime_error(full.error().message);
  // Lose the busiest robot, so the partial run has real work.
  std::map<AgentId, int> load;
  for (const auto& a : full->assignments) ++load[a.agent];
  const auto busiest = std::max_element(load.begin(), load.end(),
                                        [](const auto& x, const auto& y) { return x.second < y.second; });
  const AgentId lost = busiest->first;
  std::erase_if(c->problem.agents, [&](const Agent& a) { return a.id == lost; });
  c->problem.current = full->assignments;
  c->problem.mode = ReorgMode::kPartial;
  return c;
}

// Potential = achieves * rcf / (1 + distance / 250) from the robot's home to the goal's point.
// Homes are looked up by the number in the robot's id, as a real function would use an index.
PotentialFunction distance_potential(std::size_t team_size) {
  std::vector<Point> homes;
  std::mt19937_64 rng(7);
  for (std::size_t i = 0; i < team_size; ++i) {
    homes.push_back(Point{static_cast<double>(rng() % 1000), static_cast<double>(rng() % 1000)});
  }
  return PotentialFunction{
      .fn = [homes = std::move(homes)](const Organization& org, const Agent& agent, const Role& r,
                                       const GoalToAssign& goal) -> Score {
        const Point home = homes[std::stoul(agent.id.value().substr(5))];  // "robot0042"
        const Point at = std::get<Point>(goal.params.find("at")->second);
        const double d = std::hypot(home.x - at.x, home.y - at.y);
        return to_score(to_double(org.potential(agent, r, goal.cls)) / (1.0 + d / 250.0));
      },
      .depends_on_params = true};
}

void run(benchmark::State& state, const Case& c) {
  std::size_t assigned = 0;
  for (auto _ : state) {
    auto r = reorganize(c.problem);
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    assigned = r->assignments.size();
    benchmark::DoNotOptimize(r);
  }
  state.counters["agents"] = static_cast<double>(c.problem.agents.size());
  state.counters["goals"] = static_cast<double>(c.problem.goals.size());
  state.counters["assigned"] = static_cast<double>(assigned);
}

void BM_Full(benchmark::State& state) {
  const auto k = state.range(2) > 0 ? std::optional<int>{static_cast<int>(state.range(2))} : std::nullopt;
  static std::map<std::tuple<std::int64_t, std::int64_t, std::int64_t>, std::unique_ptr<Case>> cache;
  auto& c = cache[{state.range(0), state.range(1), state.range(2)}];
  if (!c) c = full_case(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), k);
  run(state, *c);
}
BENCHMARK(BM_Full)
    ->ArgNames({"agents", "goals", "k"})
    ->Args({10, 50, 0})
    ->Args({100, 1000, 0})
    ->Args({1000, 10000, 0})
    ->Args({1000, 10000, 15})
    ->Unit(benchmark::kMillisecond);

void BM_PartialAfterAgentLoss(benchmark::State& state) {
  const auto k = state.range(2) > 0 ? std::optional<int>{static_cast<int>(state.range(2))} : std::nullopt;
  static std::map<std::tuple<std::int64_t, std::int64_t, std::int64_t>, std::unique_ptr<Case>> cache;
  auto& c = cache[{state.range(0), state.range(1), state.range(2)}];
  if (!c) c = partial_case(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), k);
  run(state, *c);
}
BENCHMARK(BM_PartialAfterAgentLoss)
    ->ArgNames({"agents", "goals", "k"})
    ->Args({1000, 10000, 0})
    ->Args({1000, 10000, 15})
    ->Unit(benchmark::kMillisecond);

void BM_FullParamPotential(benchmark::State& state) {
  static std::map<std::pair<std::int64_t, std::int64_t>, std::unique_ptr<Case>> cache;
  auto& c = cache[{state.range(0), state.range(1)}];
  if (!c) {
    c = std::make_unique<Case>();
    c->org = ied_organization(std::nullopt, false);
    std::mt19937_64 rng(42);
    c->problem.org = &c->org;
    c->problem.agents = ied_team(c->org, static_cast<int>(state.range(0)), rng);
    c->problem.goals = ied_goals(static_cast<int>(state.range(1)), rng);
    c->problem.potential = distance_potential(c->problem.agents.size());
  }
  run(state, *c);
}
BENCHMARK(BM_FullParamPotential)
    ->ArgNames({"agents", "goals"})
    ->Args({10, 50})
    ->Args({100, 1000})
    ->Unit(benchmark::kMillisecond);

void BM_FullOneRoleMip(benchmark::State& state) {
  static std::map<std::pair<std::int64_t, std::int64_t>, std::unique_ptr<Case>> cache;
  auto& c = cache[{state.range(0), state.range(1)}];
  if (!c)
    c = full_case(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), std::nullopt, true);
  run(state, *c);
}
BENCHMARK(BM_FullOneRoleMip)
    ->ArgNames({"agents", "goals"})
    ->Args({10, 50})
    ->Args({30, 200})
    ->Unit(benchmark::kMillisecond);

// --- the goal tree: config/organizations/ied.yaml's goal model, built in code ----------------

GoalModel ied_goal_model() {
  auto cls = [](const char* id, std::vector<std::pair<const char*, ParamType>> params,
                std::vector<const char*> children = {}) {
    GoalClass g;
    g.id = GoalClassId{id};
    for (const auto& [name, type] : params) g.params.push_back(ParamSpec{name, type, {}});
    for (const char* c : children) g.children.emplace_back(c);
    return g;
  };
  auto event = [](const char* id, std::vector<std::pair<const char*, ParamType>> params) {
    EventClass e;
    e.id = EventClassId{id};
    for (const auto& [name, type] : params) e.params.push_back(ParamSpec{name, type, {}});
    return e;
  };
  auto trigger = [](const char* from, const char* to, const char* on) {
    return Trigger{GoalClassId{from}, GoalClassId{to}, EventClassId{on}, false, {}};
  };
  const std::vector<std::pair<const char*, ParamType>> object{{"object", ParamType::kString},
                                                              {"position", ParamType::kPoint}};
  GoalModel m;
  m.root = GoalClassId{"MonitorIEDs"};
  m.goals = {cls("MonitorIEDs", {}, {"InteractWithUser", "MonitorArea", "IdentifyObject", "DefuseIED"}),
             cls("InteractWithUser", {}),
             cls("MonitorArea", {{"area", ParamType::kPolygon}}, {"DivideArea", "PatrolArea"}),
             cls("DivideArea", {{"area", ParamType::kPolygon}}),
             cls("PatrolArea", {{"area_id", ParamType::kString}, {"area", ParamType::kPolygon}}),
             cls("IdentifyObject", object, {"MachineIdentification", "HumanIdentification"}),
             cls("MachineIdentification", object),
             cls("HumanIdentification", object),
             cls("DefuseIED", object)};
  m.events = {event("monitor", {{"area", ParamType::kPolygon}}),
              event("patrol", {{"area_id", ParamType::kString}, {"area", ParamType::kPolygon}}),
              event("identify", object), event("uncertain", object), event("defuse", object)};
  m.triggers = {trigger("InteractWithUser", "MonitorArea", "monitor"),
                trigger("DivideArea", "PatrolArea", "patrol"),
                trigger("PatrolArea", "IdentifyObject", "identify"),
                trigger("MachineIdentification", "HumanIdentification", "uncertain"),
                trigger("MachineIdentification", "DefuseIED", "defuse"),
                trigger("HumanIdentification", "DefuseIED", "defuse")};
  m.link();
  if (has_errors(validate(m))) throw std::runtime_error("ied_goal_model: invalid");
  return m;
}

Polygon strip(std::int64_t i) {
  const double x = static_cast<double>(i);
  return {{x, 0}, {x + 1, 0}, {x + 1, 100}, {x, 100}};
}

// The tree after initial_trigger, `monitor` and `patrols` patrol events (strip-0 .. strip-(n-1)),
// every goal Active: MonitorIEDs 1, InteractWithUser 2, MonitorArea 3, DivideArea 4, PatrolArea
// 5... Restored from a snapshot (building it with events would take hours on an O(n) tree),
// then one untimed event so that the first timed one is like any other.
GoalTree patrol_tree(const GoalModel& m, std::int64_t patrols) {
  const Polygon area{{0, 0}, {1e6, 0}, {1e6, 100}, {0, 100}};
  std::vector<GoalInstance> snap;
  auto add = [&](const char* cls, Params params, std::optional<std::uint64_t> parent) {
    const GoalId id{snap.size() + 1};
    snap.push_back(GoalInstance{id, GoalClassId{cls}, std::move(params),
                                parent ? std::optional<GoalId>{GoalId{*parent}} : std::nullopt, {},
                                GoalState::kActive});
    if (parent) snap[*parent - 1].children.push_back(id);
  };
  add("MonitorIEDs", {}, std::nullopt);
  add("InteractWithUser", {}, 1);
  add("MonitorArea", {{"area", area}}, 1);
  add("DivideArea", {{"area", area}}, 3);
  for (std::int64_t i = 0; i < patrols; ++i) {
    add("PatrolArea", {{"area_id", fmt::format("strip-{}", i)}, {"area", strip(i)}}, 3);
  }
  const GoalId next{snap.size() + 1};
  auto tree = GoalTree::restore(m, std::move(snap), next);
  if (!tree) throw std::runtime_error(tree.error().message);
  auto warm = tree->occurred(
      {EventClassId{"patrol"}, {{"area_id", std::string{"warm-up"}}, {"area", strip(-1)}}, GoalId{4}});
  if (!warm || warm->created.size() != 1) throw std::runtime_error("patrol_tree: warm-up event failed");
  return std::move(*tree);
}

// occurred(patrol) with a new area id: one new PatrolArea under a MonitorArea that already has
// N. The tree grows by one goal per iteration, so the iteration count is fixed at N/100 (at
// least 100): N grows by at most 10%.
void BM_GoalTreePatrolEvent(benchmark::State& state) {
  static const GoalModel model = ied_goal_model();
  const std::int64_t n = state.range(0);
  GoalTree tree = patrol_tree(model, n);
  std::int64_t next = n;
  for (auto _ : state) {
    auto r = tree.occurred({EventClassId{"patrol"},
                            {{"area_id", fmt::format("strip-{}", next)}, {"area", strip(next)}}, GoalId{4}});
    ++next;
    if (!r || r->added.size() != 1) {
      state.SkipWithError("patrol event did not add one goal");
      return;
    }
    benchmark::DoNotOptimize(r);
  }
  state.counters["goals"] = static_cast<double>(tree.instances().size());
}
BENCHMARK(BM_GoalTreePatrolEvent)
    ->ArgName("patrols")->Arg(1000)->Iterations(100)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GoalTreePatrolEvent)
    ->ArgName("patrols")->Arg(10000)->Iterations(100)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GoalTreePatrolEvent)
    ->ArgName("patrols")->Arg(100000)->Iterations(1000)->Unit(benchmark::kMicrosecond);

// occurred(patrol) repeating a live area: the duplicate check finds it and nothing is created.
// The tree does not change, so the iteration count is free.
void BM_GoalTreeDuplicatePatrolEvent(benchmark::State& state) {
  static const GoalModel model = ied_goal_model();
  const std::int64_t n = state.range(0);
  GoalTree tree = patrol_tree(model, n);
  std::int64_t i = 0;
  for (auto _ : state) {
    const std::int64_t k = (i++ * 7919) % n;
    auto r = tree.occurred(
        {EventClassId{"patrol"}, {{"area_id", fmt::format("strip-{}", k)}, {"area", strip(k)}}, GoalId{4}});
    if (!r || !r->empty()) {
      state.SkipWithError("duplicate patrol event changed the tree");
      return;
    }
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_GoalTreeDuplicatePatrolEvent)
    ->ArgName("patrols")
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMicrosecond);

// achieved(PatrolArea): one of N live patrols is done. Iterations: at most N/10 of them.
void BM_GoalTreeAchievePatrol(benchmark::State& state) {
  static const GoalModel model = ied_goal_model();
  const std::int64_t n = state.range(0);
  GoalTree tree = patrol_tree(model, n);
  std::uint64_t next = 5;  // the first PatrolArea
  for (auto _ : state) {
    auto r = tree.achieved(GoalId{next++});
    if (!r || r->removed.size() != 1) {
      state.SkipWithError("achieved did not remove one goal");
      return;
    }
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_GoalTreeAchievePatrol)
    ->ArgName("patrols")->Arg(1000)->Iterations(100)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GoalTreeAchievePatrol)
    ->ArgName("patrols")->Arg(10000)->Iterations(100)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GoalTreeAchievePatrol)
    ->ArgName("patrols")->Arg(100000)->Iterations(1000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace cadre::reorg

BENCHMARK_MAIN();
