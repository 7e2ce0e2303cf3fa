// Randomized comparison of reorganize() with the exhaustive reference on small instances:
// every random organization, team, goal set, current assignment and policy mix must give the
// same criteria values (oaf; moved with stability; workload with least_workload), both results
// must pass check_policies, and a shuffled copy of the input must give the identical result.
// Seeds are fixed, so a failure names its instance and reproduces.
#include <algorithm>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cadre/reorg/reorganizer.hpp"

namespace cadre::reorg {
namespace {

using ::testing::IsEmpty;

constexpr int kInstances = 3000;
constexpr int kParamInstances = 600;

struct Instance {
  Organization org;
  ReorgProblem problem;
  std::string description;
};

class Generator {
 public:
  explicit Generator(std::uint64_t seed) : rng_(seed) {}

  int uniform(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool coin(double p = 0.5) { return std::bernoulli_distribution(p)(rng_); }
  double level() {  // coarse values make ties, and so the tie rules, frequent
    static constexpr double kLevels[] = {0.0, 0.25, 0.5, 0.75, 1.0, 0.3, 0.6};
    return kLevels[uniform(0, 6)];
  }
  std::mt19937_64& rng() { return rng_; }

  // The organization and the policies; the problem's org pointer is set by the caller (the
  // Instance is moved).
  // `twins`: most agents copy an earlier agent's possesses (equal agents: the one-role search's
  // symmetry rule), and one role per agent is on more often.
  void build(Instance& in, int max_goals, bool twins = false) {
    Organization& org = in.org;
    const int roles = uniform(1, 3);
    const int agents = uniform(1, 6);
    const int goals = uniform(0, max_goals);
    for (int r = 0; r < roles; ++r) {
      Role role;
      if (r > 0 && coin(0.3)) {
        role = org.roles.back();  // a twin: equal potentials make the role tie rules matter
        if (coin()) role.achieves[GoalClassId{"g" + std::to_string(uniform(0, 2))}] = level();
      } else {
        for (int c = 0; c < 4; ++c) {
          if (coin(0.35)) role.requires_caps.emplace_back("c" + std::to_string(c));
        }
        for (int k = 0; k < 3; ++k) {
          const double v = level();
          if (v > 0.0 || coin()) role.achieves[GoalClassId{"g" + std::to_string(k)}] = v;
        }
        role.rcf = static_cast<RcfKind>(uniform(0, 3));
        for (const auto& cap : role.requires_caps) role.weights[cap] = uniform(1, 3);
      }
      role.id = RoleId{"r" + std::to_string(r)};
      org.roles.push_back(std::move(role));
    }
    ReorgProblem& p = in.problem;
    for (int a = 0; a < agents; ++a) {
      Agent agent;
      agent.id = AgentId{"a" + std::to_string(a)};
      agent.types.emplace_back(coin() ? "T0" : "T1");
      for (int c = 0; c < 4; ++c) agent.possesses[CapabilityId{"c" + std::to_string(c)}] = level();
      if (twins && a > 0 && coin(0.7)) agent.possesses = p.agents[static_cast<std::size_t>(uniform(0, a - 1))].possesses;
      p.agents.push_back(std::move(agent));
    }
    for (int g = 0; g < goals; ++g) {
      GoalToAssign goal{.id = GoalId{static_cast<std::uint64_t>(uniform(1, 3) + 3 * g)},
                        .cls = GoalClassId{"g" + std::to_string(uniform(0, 2))},
                        .params = {}};
      goal.params["zone"] = Value{std::int64_t{uniform(0, 2)}};
      goal.params["x"] = Value{static_cast<double>(uniform(0, 9))};
      p.goals.push_back(std::move(goal));
    }
    // Current assignments: some valid, some naming lost agents, unknown roles or gone goals.
    for (const auto& goal : p.goals) {
      if (!coin(0.6)) continue;
      const int a = uniform(0, agents);  // == agents: a lost agent
      const int r = uniform(0, roles);   // == roles: a role that does not exist
      p.current.push_back(
          Assignment{AgentId{"a" + std::to_string(a)}, RoleId{"r" + std::to_string(r)}, goal.id, 0});
    }
    if (coin(0.2)) p.current.push_back(Assignment{AgentId{"a0"}, RoleId{"r0"}, GoalId{999}, 0});

    AssignmentPolicies& ap = org.policies.assignment;
    const int k = uniform(0, 3);
    if (k > 0) ap.max_goals_per_agent = k;
    ap.one_role_per_agent = coin(twins ? 0.8 : 0.4);
    if (coin(0.3)) {
      RoleRestriction rr;
      rr.role = RoleId{"r" + std::to_string(uniform(0, roles - 1))};
      rr.only = coin();
      if (coin()) {
        rr.types.emplace_back(coin() ? "T0" : "T1");
      } else {
        rr.agents.emplace_back("a" + std::to_string(uniform(0, agents)));
      }
      ap.role_restrictions.push_back(std::move(rr));
    }
    if (coin(0.3)) {
      GoalPin pin;
      pin.goal_class = GoalClassId{"g" + std::to_string(uniform(0, 2))};
      if (coin()) pin.match["zone"] = Value{std::int64_t{uniform(0, 2)}};
      pin.agent = AgentId{"a" + std::to_string(uniform(0, agents))};
      ap.pins.push_back(std::move(pin));
    }
    org.policies.reorganization.stability = coin();
    org.policies.reorganization.least_workload = coin();
    p.mode = coin() ? ReorgMode::kPartial : ReorgMode::kFull;
    in.description = fmt::format(
        "{} agents, {} goals, {} roles, k={}, one_role={}, pins={}, restrictions={}, "
        "mode={}, stability={}, least_workload={}",
        agents, goals, roles, k, ap.one_role_per_agent, ap.pins.size(), ap.role_restrictions.size(),
        to_string(p.mode), org.policies.reorganization.stability, org.policies.reorganization.least_workload);
  }

 private:
  std::mt19937_64 rng_;
};

// A potential that reads the goal's "x" against the agent's number: nearer agents score more.
PotentialFunction distance_potential() {
  return PotentialFunction{
      .fn = [](const Organization& org, const Agent& agent, const Role& role,
               const GoalToAssign& goal) -> Score {
        const double home = 2.0 * std::stod(agent.id.value().substr(1));
        const double x = std::get<double>(goal.params.at("x"));
        return to_score(to_double(org.potential(agent, role, goal.cls)) / (1.0 + std::abs(home - x) / 4.0));
      },
      .depends_on_params = true};
}

void expect_same(const ReorgResult& a, const ReorgResult& b) {
  EXPECT_EQ(a.assignments, b.assignments);
  EXPECT_EQ(a.unassignable, b.unassignable);
  EXPECT_EQ(a.oaf, b.oaf);
  EXPECT_EQ(a.moved, b.moved);
  EXPECT_EQ(a.workload, b.workload);
  EXPECT_EQ(a.solver, b.solver);
}

// Returns false when the instance is too large for the reference (it is then skipped).
bool check_instance(Instance& in, std::uint64_t seed) {
  in.problem.org = &in.org;
  const ReorgProblem& problem = in.problem;
  const auto reference = reorganize_exhaustive(problem);
  if (!reference && reference.error().code == ErrorCode::kTooLarge) return false;
  SCOPED_TRACE(fmt::format("seed {}: {}", seed, in.description));
  EXPECT_TRUE(reference.has_value()) << (reference ? "" : reference.error().message);
  const auto result = reorganize(problem);
  EXPECT_TRUE(result.has_value()) << (result ? "" : result.error().message);
  if (!reference || !result) return true;

  EXPECT_EQ(result->oaf, reference->oaf);
  const auto& pol = in.org.policies.reorganization;
  if (pol.stability) {
    EXPECT_EQ(result->moved, reference->moved);
  }
  // With stability off, workload ranks right after oaf; with it on, after moved, which the
  // line above has already compared.
  if (pol.least_workload) {
    EXPECT_EQ(result->workload, reference->workload);
  }
  EXPECT_THAT(check_policies(problem, *result), IsEmpty());
  EXPECT_THAT(check_policies(problem, *reference), IsEmpty());
  EXPECT_EQ(result->gap, 0);
  if (in.org.policies.assignment.one_role_per_agent) {
    // The search alone, without the dives' incumbents: its branching, domination and symmetry
    // rules must not lose the optimum.
    ReorgProblem bare = problem;
    bare.one_role_dives = false;
    const auto searched = reorganize(bare);
    EXPECT_TRUE(searched.has_value()) << (searched ? "" : searched.error().message);
    if (searched) {
      EXPECT_EQ(searched->oaf, reference->oaf) << "search without dives";
      if (pol.stability) {
        EXPECT_EQ(searched->moved, reference->moved) << "search without dives";
      }
      if (pol.least_workload) {
        EXPECT_EQ(searched->workload, reference->workload) << "search without dives";
      }
      EXPECT_EQ(searched->gap, 0);
      EXPECT_THAT(check_policies(problem, *searched), IsEmpty());
    }
    // The former GLPK path, still available for comparison, agrees on every criterion.
    ReorgProblem glpk = problem;
    glpk.one_role_method = OneRoleMethod::kGlpk;
    const auto mip = reorganize(glpk);
    EXPECT_TRUE(mip.has_value()) << (mip ? "" : mip.error().message);
    if (mip) {
      EXPECT_EQ(mip->oaf, reference->oaf);
      if (pol.stability) {
        EXPECT_EQ(mip->moved, reference->moved);
      }
      if (pol.least_workload) {
        EXPECT_EQ(mip->workload, reference->workload);
      }
      EXPECT_THAT(check_policies(problem, *mip), IsEmpty());
    }
  }

  ReorgProblem shuffled = problem;
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::shuffle(shuffled.agents.begin(), shuffled.agents.end(), rng);
  std::shuffle(shuffled.goals.begin(), shuffled.goals.end(), rng);
  std::shuffle(shuffled.current.begin(), shuffled.current.end(), rng);
  const auto again = reorganize(shuffled);
  EXPECT_TRUE(again.has_value());
  if (again) expect_same(*result, *again);
  return true;
}

// One role per agent with the search cut short: the answer still obeys every policy, its oaf is
// at most the optimum and its reported gap covers the difference; replicas get the same answer.
TEST(ReorganizerProperty, OneRoleSearchStoppedByItsWorkLimitReportsAProvenGap) {
  int checked = 0;
  int short_of_optimum = 0;
  for (std::uint64_t seed = 1; checked < 600 && seed < 20'000; ++seed) {
    Generator gen(seed);
    Instance in;
    gen.build(in, 8);
    if (!in.org.policies.assignment.one_role_per_agent) continue;
    in.problem.org = &in.org;
    const auto reference = reorganize_exhaustive(in.problem);
    if (!reference) continue;
    ++checked;
    SCOPED_TRACE(fmt::format("seed {}: {}", seed, in.description));
    for (const std::int64_t limit : {1, 2, 4}) {
      ReorgProblem cut = in.problem;
      cut.work_limit = limit;
      const auto r = reorganize(cut);
      ASSERT_TRUE(r.has_value()) << r.error().message;
      EXPECT_THAT(check_policies(cut, *r), IsEmpty());
      EXPECT_LE(r->oaf, reference->oaf);
      EXPECT_GE(r->oaf + r->gap, reference->oaf);
      EXPECT_LE(r->work, limit + 2 * static_cast<std::int64_t>(cut.agents.size()) + 1);
      if (r->oaf < reference->oaf) ++short_of_optimum;
      const auto again = reorganize(cut);
      ASSERT_TRUE(again.has_value());
      EXPECT_EQ(again->assignments, r->assignments);
      EXPECT_EQ(again->gap, r->gap);
    }
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_EQ(checked, 600);
  EXPECT_GT(short_of_optimum, 0) << "no limit ever cut the search short: the test checks nothing";
}

TEST(ReorganizerProperty, MatchesExhaustiveSearchWithEqualAgents) {
  int checked = 0;
  for (std::uint64_t seed = 1; checked < 1500; ++seed) {
    ASSERT_LT(seed, 30'000U) << "too many instances were too large for the reference";
    Generator gen(seed + 7'000'000);
    Instance in;
    gen.build(in, 8, /*twins=*/true);
    if (check_instance(in, seed)) ++checked;
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_EQ(checked, 1500);
}

TEST(ReorganizerProperty, MatchesExhaustiveSearchOnRandomInstances) {
  int checked = 0;
  for (std::uint64_t seed = 1; checked < kInstances; ++seed) {
    ASSERT_LT(seed, 20U * kInstances) << "too many instances were too large for the reference";
    Generator gen(seed);
    Instance in;
    gen.build(in, 8);
    if (check_instance(in, seed)) ++checked;
    if (::testing::Test::HasFailure()) break;  // one reproducible failure is enough
  }
  EXPECT_EQ(checked, kInstances);
}

TEST(ReorganizerProperty, MatchesExhaustiveSearchWithParameterDependentPotential) {
  int checked = 0;
  for (std::uint64_t seed = 100'001; checked < kParamInstances; ++seed) {
    ASSERT_LT(seed, 100'001U + 20U * kParamInstances);
    Generator gen(seed);
    Instance in;
    gen.build(in, 7);
    in.problem.potential = distance_potential();
    if (check_instance(in, seed)) ++checked;
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_EQ(checked, kParamInstances);
}

}  // namespace
}  // namespace cadre::reorg
