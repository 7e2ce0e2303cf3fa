// The reorganizer's front: canonicalization (Prepared), dispatch to the flow or MIP solver, and
// check_policies. The solvers live in reorganizer_{flow,mip,exhaustive}.cpp.
#include "cadre/reorg/reorganizer.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include <fmt/format.h>

#include "reorganizer_internal.hpp"

namespace cadre::reorg {
namespace detail {
namespace {

// Sorts 0..n-1 by `less`, skipping the sort when the input is already in order (the usual case:
// callers pass back what the reorganizer returned, in id order).
template <typename Less>
std::vector<int> canonical_order(std::size_t n, Less less) {
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  if (!std::is_sorted(order.begin(), order.end(), less)) std::sort(order.begin(), order.end(), less);
  return order;
}

bool pin_matches(const GoalPin& pin, const GoalToAssign& goal) {
  if (pin.goal_class != goal.cls) return false;
  for (const auto& [key, value] : pin.match) {
    if (goal.params.find(key) == goal.params.end()) return false;
  }
  return matches_common(pin.match, goal.params);
}

}  // namespace

Result<Prepared> Prepared::make(const ReorgProblem& problem) {
  if (problem.org == nullptr) return fail(ErrorCode::kInvalidInput, "reorganize: no organization");
  Prepared p;
  p.problem_ = &problem;
  p.org_ = problem.org;
  const Organization& org = *problem.org;
  p.params_potential_ = problem.potential.fn && problem.potential.depends_on_params;
  p.mode_ = problem.mode;
  const AssignmentPolicies& ap = org.policies.assignment;
  p.one_role_ = ap.one_role_per_agent;
  p.stability_ = org.policies.reorganization.stability;
  p.least_workload_ = org.policies.reorganization.least_workload;
  p.balance_tolerance_ = std::clamp(org.policies.reorganization.balance_tolerance, 0.0, 1.0);

  // Agents by id.
  const auto agent_order = canonical_order(problem.agents.size(), [&](int x, int y) {
    return problem.agents[static_cast<std::size_t>(x)].id < problem.agents[static_cast<std::size_t>(y)].id;
  });
  p.agents_.reserve(agent_order.size());
  p.agent_by_id_.reserve(agent_order.size());
  for (int i : agent_order) {
    const Agent& a = problem.agents[static_cast<std::size_t>(i)];
    if (!p.agents_.empty() && p.agents_.back()->id == a.id) {
      return fail(ErrorCode::kInvalidInput, "reorganize: agent {} is listed twice", a.id);
    }
    p.agent_by_id_.emplace(std::string_view{a.id.value()}, static_cast<int>(p.agents_.size()));
    p.agents_.push_back(&a);
  }

  // Goals by id.
  const auto goal_order = canonical_order(problem.goals.size(), [&](int x, int y) {
    return problem.goals[static_cast<std::size_t>(x)].id < problem.goals[static_cast<std::size_t>(y)].id;
  });
  p.goals_.reserve(goal_order.size());
  p.goal_ids_.reserve(goal_order.size());
  for (int i : goal_order) {
    const GoalToAssign& g = problem.goals[static_cast<std::size_t>(i)];
    if (!p.goals_.empty() && p.goals_.back()->id == g.id) {
      return fail(ErrorCode::kInvalidInput, "reorganize: goal {} is listed twice", g.id);
    }
    p.goals_.push_back(&g);
    p.goal_ids_.push_back(g.id.value);
  }
  const int goal_count = p.goal_count();
  p.capacity_ = ap.max_goals_per_agent ? std::clamp(*ap.max_goals_per_agent, 0, goal_count) : goal_count;

  // Roles by id; a duplicate id resolves to the first, as Organization::find_role does.
  for (const Role& r : org.roles) {
    if (std::none_of(p.roles_.begin(), p.roles_.end(), [&](const Role* q) { return q->id == r.id; })) {
      p.roles_.push_back(&r);
    }
  }
  std::sort(p.roles_.begin(), p.roles_.end(), [](const Role* x, const Role* y) { return x->id < y->id; });
  for (std::size_t r = 0; r < p.roles_.size(); ++r) {
    p.role_by_id_.emplace(std::string_view{p.roles_[r]->id.value()}, static_cast<int>(r));
  }

  // Goal classes by id. Only roles that achieve a class can score for it (OMACS: achieves 0
  // means the role cannot achieve the goal), with a custom potential too.
  std::vector<const GoalClassId*> classes;
  for (const GoalToAssign* g : p.goals_) classes.push_back(&g->cls);
  std::sort(classes.begin(), classes.end(),
            [](const GoalClassId* x, const GoalClassId* y) { return *x < *y; });
  classes.erase(std::unique(classes.begin(), classes.end(),
                            [](const GoalClassId* x, const GoalClassId* y) { return *x == *y; }),
                classes.end());
  p.goal_class_.resize(p.goals_.size());
  p.class_sample_.assign(classes.size(), nullptr);
  for (std::size_t g = 0; g < p.goals_.size(); ++g) {
    const auto it = std::lower_bound(classes.begin(), classes.end(), &p.goals_[g]->cls,
                                     [](const GoalClassId* x, const GoalClassId* y) { return *x < *y; });
    const auto c = static_cast<std::size_t>(it - classes.begin());
    p.goal_class_[g] = static_cast<int>(c);
    if (p.class_sample_[c] == nullptr) p.class_sample_[c] = p.goals_[g];
  }
  p.class_roles_.resize(classes.size());
  for (std::size_t c = 0; c < classes.size(); ++c) {
    for (std::size_t r = 0; r < p.roles_.size(); ++r) {
      const auto it = p.roles_[r]->achieves.find(*classes[c]);
      if (it != p.roles_[r]->achieves.end() && it->second > 0.0) p.class_roles_[c].push_back(static_cast<int>(r));
    }
  }
  if (p.class_only()) {
    p.potential_cache_.assign(p.agents_.size() * classes.size() * p.roles_.size(), Score{-1});
  }
  if (problem.potential.fn) p.may_play_cache_.assign(p.agents_.size() * p.roles_.size(), std::int8_t{-1});

  // Pins: the first matching pin wins.
  p.goal_pin_.assign(p.goals_.size(), kNone);
  if (!ap.pins.empty()) {
    for (std::size_t g = 0; g < p.goals_.size(); ++g) {
      for (const GoalPin& pin : ap.pins) {
        if (!pin_matches(pin, *p.goals_[g])) continue;
        const int a = p.agent_index(pin.agent);
        p.goal_pin_[g] = a == kNone ? kPinnedAway : a;
        break;
      }
    }
  }

  // Current assignments, canonical order (goal, agent, role); the first valid one of a goal counts.
  const auto& cur = problem.current;
  const auto cur_order = canonical_order(cur.size(), [&](int x, int y) {
    const Assignment& u = cur[static_cast<std::size_t>(x)];
    const Assignment& v = cur[static_cast<std::size_t>(y)];
    return std::tie(u.goal, u.agent, u.role) < std::tie(v.goal, v.agent, v.role);
  });
  p.cur_agent_.assign(p.goals_.size(), kNone);
  p.cur_role_.assign(p.goals_.size(), kNone);
  for (int i : cur_order) {
    const Assignment& as = cur[static_cast<std::size_t>(i)];
    const int g = p.goal_index(as.goal);
    if (g == kNone || p.cur_agent(g) != kNone) continue;
    const int a = p.agent_index(as.agent);
    const int r = p.role_index(as.role);
    if (a == kNone || r == kNone || !p.pin_allows(a, g)) continue;
    if (p.potential(a, r, g) <= 0) continue;
    p.cur_agent_[static_cast<std::size_t>(g)] = a;
    p.cur_role_[static_cast<std::size_t>(g)] = r;
    ++p.valid_current_count_;
  }

  // kPartial: keep the valid ones that fit k and one-role, in goal id order.
  p.fixed_.assign(p.goals_.size(), 0);
  p.fixed_load_.assign(p.agents_.size(), 0);
  p.fixed_role_.assign(p.agents_.size(), kNone);
  if (p.mode_ == ReorgMode::kPartial) {
    for (int g = 0; g < goal_count; ++g) {
      const int a = p.cur_agent(g);
      if (a == kNone) continue;
      const int r = p.cur_role(g);
      auto& load = p.fixed_load_[static_cast<std::size_t>(a)];
      auto& role = p.fixed_role_[static_cast<std::size_t>(a)];
      if (load >= p.capacity_) continue;
      if (p.one_role_ && role != kNone && role != r) continue;
      p.fixed_[static_cast<std::size_t>(g)] = 1;
      ++load;
      role = r;
    }
  }
  return p;
}

int Prepared::agent_index(const AgentId& id) const {
  const auto it = agent_by_id_.find(std::string_view{id.value()});
  return it == agent_by_id_.end() ? kNone : it->second;
}

int Prepared::role_index(const RoleId& id) const {
  const auto it = role_by_id_.find(std::string_view{id.value()});
  return it == role_by_id_.end() ? kNone : it->second;
}

int Prepared::goal_index(GoalId id) const {
  const auto it = std::lower_bound(goal_ids_.begin(), goal_ids_.end(), id.value);
  if (it == goal_ids_.end() || *it != id.value) return kNone;
  return static_cast<int>(it - goal_ids_.begin());
}

bool Prepared::may_play(int a, int r) const {
  auto& cached = may_play_cache_[static_cast<std::size_t>(a) * roles_.size() + static_cast<std::size_t>(r)];
  if (cached < 0) cached = org_->may_play(agent(a), role(r).id) ? 1 : 0;
  return cached == 1;
}

Score Prepared::compute_potential(int a, int r, const GoalToAssign& goal) const {
  const PotentialFunction& pf = problem_->potential;
  if (!pf.fn) return org_->potential(agent(a), role(r), goal.cls);
  // A custom potential refines achieves * rcf: it still needs a role that achieves the class
  // and obeys the role restrictions, and it stays a Score in [0, 1] so that the flow's cost
  // scaling cannot overflow.
  const auto it = role(r).achieves.find(goal.cls);
  if (it == role(r).achieves.end() || !(it->second > 0.0)) return 0;
  if (!may_play(a, r)) return 0;
  return std::clamp(pf.fn(*org_, agent(a), role(r), goal), Score{0}, kScoreOne);
}

Score Prepared::potential(int a, int r, int g) const {
  if (params_potential_) return compute_potential(a, r, goal(g));
  const auto c = static_cast<std::size_t>(goal_class(g));
  const std::size_t idx =
      (static_cast<std::size_t>(a) * class_roles_.size() + c) * roles_.size() + static_cast<std::size_t>(r);
  Score& cached = potential_cache_[idx];
  if (cached < 0) cached = compute_potential(a, r, *class_sample_[c]);
  return cached;
}

std::vector<Pick> Prepared::fixed_picks() const {
  std::vector<Pick> picks(goals_.size());
  for (int g = 0; g < goal_count(); ++g) {
    if (!fixed(g)) continue;
    Pick& pk = picks[static_cast<std::size_t>(g)];
    pk.agent = cur_agent(g);
    pk.role = cur_role(g);
    pk.potential = potential(pk.agent, pk.role, g);
  }
  return picks;
}

ReorgResult Prepared::to_result(const std::vector<Pick>& picks, std::string solver) const {
  ReorgResult out;
  out.solver = std::move(solver);
  out.assignments.reserve(picks.size());
  std::vector<std::int64_t> load(agents_.size(), 0);
  for (std::size_t g = 0; g < picks.size(); ++g) {
    const Pick& pk = picks[g];
    if (pk.agent == kNone) {
      out.unassignable.push_back(goals_[g]->id);
      if (cur_agent_[g] != kNone) ++out.moved;
      continue;
    }
    out.assignments.push_back(Assignment{.agent = agent(pk.agent).id,
                                         .role = role(pk.role).id,
                                         .goal = goals_[g]->id,
                                         .potential = pk.potential});
    out.oaf += pk.potential;
    ++load[static_cast<std::size_t>(pk.agent)];
    if (cur_agent_[g] != kNone && (cur_agent_[g] != pk.agent || cur_role_[g] != pk.role)) ++out.moved;
  }
  for (const std::int64_t l : load) out.workload += l * l;
  return out;
}

int Prepared::rebalance(std::vector<Pick>& picks) const {
  constexpr std::int64_t kMaxChecks = 10'000'000;
  const auto n_agents = static_cast<std::size_t>(agent_count());
  std::vector<int> load(n_agents, 0);
  std::vector<int> role_of(n_agents, kNone);  // one_role_per_agent: the role an agent plays
  std::vector<std::vector<int>> held(n_agents);  // goals per agent, ascending
  for (int g = 0; g < goal_count(); ++g) {
    const Pick& pk = picks[static_cast<std::size_t>(g)];
    if (pk.agent == kNone) continue;
    const auto a = static_cast<std::size_t>(pk.agent);
    ++load[a];
    role_of[a] = pk.role;
    held[a].push_back(g);
  }
  std::int64_t checks = 0;
  int moves = 0;
  // The role `b` would take `g` in at a potential >= `floor` (kNone: none).
  auto role_for = [&](int b, int g, Score floor) {
    const auto bi = static_cast<std::size_t>(b);
    int best = kNone;
    Score best_s = 0;
    for (const int r : class_roles(goal_class(g))) {
      if (one_role_ && load[bi] > 0 && role_of[bi] != r) continue;
      const Score s = potential(b, r, g);
      if (s < floor || s <= 0) continue;
      if (best == kNone || s > best_s) {
        best = r;
        best_s = s;
      }
    }
    return std::pair{best, best_s};
  };
  for (;;) {
    // Agents by load, most loaded first (then index); candidates by load, least first.
    std::vector<int> order(n_agents);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int x, int y) {
      return load[static_cast<std::size_t>(x)] > load[static_cast<std::size_t>(y)];
    });
    if (order.empty()) return moves;
    const int min_load = load[static_cast<std::size_t>(order.back())];
    bool moved = false;
    for (const int a : order) {
      const auto ai = static_cast<std::size_t>(a);
      if (load[ai] - min_load < 2 || checks > kMaxChecks) break;
      for (std::size_t k = held[ai].size(); k-- > 0 && !moved;) {
        const int g = held[ai][k];
        Pick& pk = picks[static_cast<std::size_t>(g)];
        for (auto b_it = order.rbegin(); b_it != order.rend(); ++b_it) {
          const int b = *b_it;
          const auto bi = static_cast<std::size_t>(b);
          if (load[bi] > load[ai] - 2) break;
          if (++checks > kMaxChecks) break;
          if (load[bi] >= capacity_ || !pin_allows(b, g)) continue;
          const auto floor = static_cast<Score>(
              std::ceil((1.0 - balance_tolerance_) * static_cast<double>(pk.potential) - 1e-9));
          const auto [r, s] = role_for(b, g, floor);
          if (r == kNone) continue;
          pk = Pick{.agent = b, .role = r, .potential = s};
          held[ai].erase(held[ai].begin() + static_cast<std::ptrdiff_t>(k));
          held[bi].insert(std::lower_bound(held[bi].begin(), held[bi].end(), g), g);
          --load[ai];
          ++load[bi];
          role_of[bi] = r;
          moved = true;
          ++moves;
          break;
        }
      }
      if (moved) break;
    }
    if (!moved) return moves;
  }
}

}  // namespace detail

Result<ReorgResult> reorganize(const ReorgProblem& problem) {
  auto prepared = detail::Prepared::make(problem);
  if (!prepared) return std::unexpected(prepared.error());
  const detail::Prepared& p = *prepared;
  if (p.one_role()) {
    const bool glpk = problem.one_role_method == OneRoleMethod::kGlpk;
    auto answer = glpk ? detail::solve_mip(p, problem.work_limit)
                       : detail::solve_bnb(p, problem.work_limit, problem.one_role_dives);
    if (!answer) return std::unexpected(answer.error());
    const int rebalanced = problem.rebalance ? p.rebalance(answer->picks) : 0;
    ReorgResult out = p.to_result(answer->picks, glpk ? "mip" : "bnb");
    out.gap = answer->gap;
    out.work = answer->work;
    out.rebalanced = rebalanced;
    return out;
  }
  auto picks = detail::solve_flow(p);
  if (!picks) return std::unexpected(picks.error());
  const int rebalanced = problem.rebalance ? p.rebalance(*picks) : 0;
  ReorgResult out = p.to_result(*picks, "flow");
  out.rebalanced = rebalanced;
  return out;
}

std::vector<std::string> check_policies(const ReorgProblem& problem, const ReorgResult& result) {
  std::vector<std::string> v;
  auto prepared = detail::Prepared::make(problem);
  if (!prepared) {
    v.push_back(fmt::format("invalid problem: {}", prepared.error().message));
    return v;
  }
  const detail::Prepared& p = *prepared;
  const Organization& org = *problem.org;
  const int goals = p.goal_count();

  std::vector<detail::Pick> picks(static_cast<std::size_t>(goals));
  std::vector<int> load(static_cast<std::size_t>(p.agent_count()), 0);
  std::vector<int> agent_role(static_cast<std::size_t>(p.agent_count()), detail::kNone);
  Score oaf = 0;
  for (std::size_t i = 0; i < result.assignments.size(); ++i) {
    const Assignment& as = result.assignments[i];
    if (i > 0 && !(result.assignments[i - 1].goal < as.goal)) {
      v.push_back(fmt::format("assignments not in strict goal id order at goal {}", as.goal));
    }
    const int g = p.goal_index(as.goal);
    const int a = p.agent_index(as.agent);
    const int r = p.role_index(as.role);
    if (g == detail::kNone) {
      v.push_back(fmt::format("goal {} is not in the problem", as.goal));
      continue;
    }
    if (a == detail::kNone) {
      v.push_back(fmt::format("goal {}: agent {} is not live", as.goal, as.agent));
      continue;
    }
    if (r == detail::kNone) {
      v.push_back(fmt::format("goal {}: role {} does not exist", as.goal, as.role));
      continue;
    }
    auto& pk = picks[static_cast<std::size_t>(g)];
    if (pk.agent != detail::kNone) {
      v.push_back(fmt::format("goal {} is assigned more than once", as.goal));
      continue;
    }
    pk = detail::Pick{.agent = a, .role = r, .potential = as.potential};
    oaf += as.potential;
    const Score expected = p.potential(a, r, g);
    if (as.potential != expected) {
      v.push_back(fmt::format("goal {}: potential {} but <{}, {}> has {}", as.goal, as.potential, as.agent,
                              as.role, expected));
    }
    if (expected <= 0)
      v.push_back(fmt::format("goal {}: <{}, {}> has potential 0", as.goal, as.agent, as.role));
    if (!org.may_play(p.agent(a), as.role)) {
      v.push_back(
          fmt::format("goal {}: a role restriction forbids {} the role {}", as.goal, as.agent, as.role));
    }
    if (!p.pin_allows(a, g))
      v.push_back(fmt::format("goal {}: pinned to another agent than {}", as.goal, as.agent));
    ++load[static_cast<std::size_t>(a)];
    auto& ar = agent_role[static_cast<std::size_t>(a)];
    if (p.one_role() && ar != detail::kNone && ar != r) {
      v.push_back(fmt::format("agent {} plays two roles ({} and {})", as.agent, p.role(ar).id, as.role));
    }
    if (ar == detail::kNone) ar = r;
  }
  if (const auto& k = org.policies.assignment.max_goals_per_agent) {
    for (int a = 0; a < p.agent_count(); ++a) {
      if (load[static_cast<std::size_t>(a)] > std::max(0, *k)) {
        v.push_back(fmt::format("agent {} has {} goals, more than {}", p.agent(a).id,
                                load[static_cast<std::size_t>(a)], *k));
      }
    }
  }
  if (p.mode() == ReorgMode::kPartial && !problem.rebalance) {
    for (int g = 0; g < goals; ++g) {
      if (!p.fixed(g)) continue;
      const auto& pk = picks[static_cast<std::size_t>(g)];
      if (pk.agent != p.cur_agent(g) || pk.role != p.cur_role(g)) {
        v.push_back(fmt::format("partial: the valid assignment of goal {} to <{}, {}> was not kept",
                                p.goal(g).id, p.agent(p.cur_agent(g)).id, p.role(p.cur_role(g)).id));
      }
    }
  }
  // The summary fields must describe the assignments.
  std::vector<GoalId> unassigned;
  int moved = 0;
  std::int64_t workload = 0;
  for (int g = 0; g < goals; ++g) {
    const auto& pk = picks[static_cast<std::size_t>(g)];
    if (pk.agent == detail::kNone) unassigned.push_back(p.goal(g).id);
    if (p.cur_agent(g) != detail::kNone && (pk.agent != p.cur_agent(g) || pk.role != p.cur_role(g))) ++moved;
  }
  for (const int l : load) workload += std::int64_t{l} * l;
  if (unassigned != result.unassignable)
    v.push_back("unassignable does not list exactly the unassigned goals");
  if (oaf != result.oaf) v.push_back(fmt::format("oaf {} but the assignments sum to {}", result.oaf, oaf));
  if (moved != result.moved)
    v.push_back(fmt::format("moved {} but {} valid assignments moved", result.moved, moved));
  if (workload != result.workload) {
    v.push_back(fmt::format("workload {} but the loads give {}", result.workload, workload));
  }
  return v;
}

}  // namespace cadre::reorg
