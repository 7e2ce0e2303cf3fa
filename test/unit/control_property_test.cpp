// Randomized walks of the Control Component: after every step (new goals, achievements,
// possesses changes up and down, agents lost and back, forbid/allow, explicit reorganizations),
// every reported potential equals the one recomputed from the organization and the agents as
// they are now, the reported oaf is their sum and never above the optimum of the current team
// (the exhaustive reference), and `mode` is `none` exactly when the reorganizer did not run;
// a quarter of the steps are batches of two inputs (defer, defer, flush).
// Seeds are fixed, so a failure names its walk and step.
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cadre/reorg/control.hpp"
#include "cadre/testing/models.hpp"

namespace cadre::reorg {
namespace {

constexpr int kWalks = 300;
constexpr int kSteps = 40;

class Walk {
 public:
  explicit Walk(std::uint64_t seed) : rng_(seed) {}

  int uniform(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool coin(double p = 0.5) { return std::bernoulli_distribution(p)(rng_); }
  double level() {
    static constexpr double kLevels[] = {0.0, 0.3, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0};
    return kLevels[uniform(0, 7)];
  }

  // Root = AND(Watch, Go(n)); event go(n) from Watch creates a Go. Random roles over four
  // capabilities achieve Watch and Go; random policies.
  Organization org() {
    Organization o;
    o.name = "walk";
    o.goals = testing::ModelBuilder{"Root"}
                  .goal("Root", Decomposition::kAnd, {"Watch", "Go"})
                  .leaf("Watch")
                  .leaf("Go", {{"n", ParamType::kInt}})
                  .event("go", {{"n", ParamType::kInt}})
                  .trigger("Watch", "Go", "go")
                  .build();
    for (int c = 0; c < 4; ++c) o.capabilities.push_back({CapabilityId{"c" + std::to_string(c)}, "", {}});
    const int roles = uniform(1, 4);
    for (int r = 0; r < roles; ++r) {
      Role role;
      role.id = RoleId{"r" + std::to_string(r)};
      for (int c = 0; c < 4; ++c) {
        if (coin(0.4)) role.requires_caps.emplace_back("c" + std::to_string(c));
      }
      if (role.requires_caps.empty()) role.requires_caps.emplace_back("c" + std::to_string(uniform(0, 3)));
      role.achieves[GoalClassId{"Go"}] = level();
      if (coin(0.5)) role.achieves[GoalClassId{"Watch"}] = level();
      role.rcf = static_cast<RcfKind>(uniform(0, 3));
      o.roles.push_back(std::move(role));
    }
    o.agent_types = {{AgentTypeId{"T"}, {}, "", {}}};
    auto& ap = o.policies.assignment;
    if (coin(0.6)) ap.max_goals_per_agent = uniform(1, 3);
    ap.one_role_per_agent = coin(0.4);
    auto& rp = o.policies.reorganization;
    rp.stability = coin(0.7);
    rp.least_workload = coin(0.7);
    rp.on_change = coin(0.7) ? ReorgMode::kPartial : ReorgMode::kFull;
    static constexpr double kThresholds[] = {0.0, 0.5, 0.8, 0.95};
    rp.degrade_threshold = kThresholds[uniform(0, 3)];
    return o;
  }

  Agent agent(int i) {
    Agent a{AgentId{"a" + std::to_string(i)}, {AgentTypeId{"T"}}, {}, {}};
    for (int c = 0; c < 4; ++c) a.possesses[CapabilityId{"c" + std::to_string(c)}] = level();
    return a;
  }

  // One random input that the component may accept (a rejected one changes nothing).
  Input input(const ControlComponent& cc, int agents, int& next_n) {
    const auto leaves = cc.goals().active_leaves();
    const AgentId who{"a" + std::to_string(uniform(0, agents - 1))};
    switch (uniform(0, 9)) {
      case 0:
      case 1: {  // a new Go from the Watch goal
        for (GoalId id : leaves) {
          if (cc.goals().find(id)->cls == GoalClassId{"Watch"}) {
            Params params;
            params["n"] = Value{std::int64_t{next_n++}};
            return AppEvent{EventClassId{"go"}, params, id};
          }
        }
        return Reorganize{ReorgMode::kPartial};
      }
      case 2: {
        for (GoalId id : leaves) {
          if (cc.goals().find(id)->cls == GoalClassId{"Go"} && coin(0.5)) return GoalAchieved{id};
        }
        return Reorganize{ReorgMode::kFull};
      }
      case 3:
      case 4:
      case 5:  // possesses drift, mostly small steps (below a degrade threshold or not)
        return PossessesChanged{who, CapabilityId{"c" + std::to_string(uniform(0, 3))}, level()};
      case 6: {
        const auto& rec = cc.agents().at(who);
        if (rec.live) return AgentLost{who};
        Agent back = rec.agent;
        for (auto& [cap, v] : back.possesses) v = level();
        return AgentJoined{back};
      }
      case 7:
        return ForbidRole{RoleId{"r" + std::to_string(uniform(0, static_cast<int>(cc.organization().roles.size()) - 1))},
                          who};
      case 8:
        return AllowRole{RoleId{"r" + std::to_string(uniform(0, static_cast<int>(cc.organization().roles.size()) - 1))},
                         who};
      default:
        return Reorganize{coin() ? ReorgMode::kPartial : ReorgMode::kFull};
    }
  }

 private:
  std::mt19937_64 rng_;
};

// The checks after one step; `what` names the walk and step.
void check_step(const ControlComponent& cc, const StepReport& r, const std::string& what) {
  SCOPED_TRACE(what);
  const Organization& org = cc.organization();
  Score sum = 0;
  for (const Assignment& a : cc.assignments()) {
    const Role* role = org.find_role(a.role);
    ASSERT_NE(role, nullptr);
    const Score now = org.potential(cc.agents().at(a.agent).agent, *role, cc.goals().find(a.goal)->cls);
    EXPECT_EQ(a.potential, now) << fmt::format("goal {} on {} as {}", a.goal, a.agent, a.role);
    EXPECT_GT(a.potential, 0);
    sum += a.potential;
  }
  EXPECT_EQ(r.oaf, sum);
  EXPECT_EQ(cc.oaf(), sum);
  EXPECT_EQ(r.reorganized, r.mode != StepMode::kNone);
  for (const Assignment& a : r.added) {
    bool published = false;
    for (const Assignment& b : cc.assignments()) published = published || a == b;
    EXPECT_TRUE(published) << fmt::format("added assignment of goal {} is not the current one", a.goal);
  }

  // Never above what the current team can reach.
  ReorgProblem best;
  best.org = &org;
  for (const auto& [id, rec] : cc.agents()) {
    if (rec.available()) best.agents.push_back(rec.agent);
  }
  for (GoalId id : cc.goals().active_leaves()) {
    const GoalInstance* g = cc.goals().find(id);
    best.goals.push_back({id, g->cls, g->params});
  }
  best.mode = ReorgMode::kFull;
  const auto optimum = reorganize_exhaustive(best);
  if (optimum) {
    EXPECT_LE(sum, optimum->oaf);
  }
}

TEST(ControlProperty, ReportedPotentialsAndOafAreTheCurrentOnesAfterEveryStep) {
  int steps = 0;
  int unchanged_with_new_potential = 0;  // the case of the bug: no reorganization, new potentials
  for (std::uint64_t seed = 1; seed <= kWalks; ++seed) {
    Walk walk(seed);
    ControlComponent cc{walk.org()};
    const int agents = walk.uniform(2, 5);
    for (int i = 0; i < agents; ++i) ASSERT_TRUE(cc.add_agent(walk.agent(i)));
    auto first = cc.start();
    ASSERT_TRUE(first.has_value());
    check_step(cc, *first, fmt::format("walk {} start", seed));
    int next_n = 1;
    for (int s = 0; s < kSteps; ++s) {
      const Input in = walk.input(cc, agents, next_n);
      Result<StepReport> r = fail(ErrorCode::kInvalidInput, "not applied");
      if (walk.coin(0.25)) {
        // A batch of two, reasoned about once (the service's way).
        const bool first_ok = cc.defer(in).has_value();
        const bool second_ok = cc.defer(walk.input(cc, agents, next_n)).has_value();
        if (!first_ok && !second_ok) continue;
        r = cc.flush();
      } else {
        r = cc.apply(in);
      }
      if (!r) continue;  // rejected: nothing changed
      ++steps;
      if (!r->reorganized && !r->updated.empty()) ++unchanged_with_new_potential;
      check_step(cc, *r, fmt::format("walk {} step {}: {}", seed, s, describe(in)));
      if (::testing::Test::HasFailure()) return;
    }
  }
  EXPECT_GT(steps, kWalks * kSteps / 2);
  EXPECT_GT(unchanged_with_new_potential, 0) << "the walks never changed a potential without reorganizing";
}

}  // namespace
}  // namespace cadre::reorg
