// Private to the reorganizer: the canonical form of a ReorgProblem shared by the flow, MIP and
// exhaustive solvers and by check_policies, so that all four agree on what "valid", "fixed",
// "pinned" and "potential" mean.
//
// Everything is index based: agents, goals and roles are numbered in id order (the canonical
// order), and every later choice is made by index, so the input vectors' order never matters.
#pragma once

#include <cstdint>
#include <limits>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "cadre/reorg/reorganizer.hpp"

namespace cadre::reorg::detail {

inline constexpr int kNone = -1;        // no agent / role / pin
inline constexpr int kPinnedAway = -2;  // goal_pin: pinned to an agent that is not live
inline constexpr int kAnyRole = -1;     // role filter: any role
inline constexpr int kNoRole = -2;      // role filter: the agent may take nothing
// Role filter: at_least_role(r) lets the agent use any role with index >= r (the one-role
// search's undecided members of a class of equal agents).
inline constexpr int at_least_role(int r) { return -3 - r; }
// True when filter value f lets the agent use role r.
inline constexpr bool role_allowed(int f, int r) { return f == kAnyRole || f == r || (f <= -3 && r >= -3 - f); }
// True when f leaves the agent's role open (kAnyRole or at_least_role).
inline constexpr bool role_free(int f) { return f == kAnyRole || f <= -3; }

// One goal's place in a solution (indices into Prepared).
struct Pick {
  int agent = kNone;
  int role = kNone;
  Score potential = 0;
};

class Prepared {
 public:
  // Canonicalizes `problem`; fails on a null organization or duplicate agent / goal ids.
  // O((A + G + C) log) plus one potential per current assignment (potentials are lazy).
  [[nodiscard]] static Result<Prepared> make(const ReorgProblem& problem);

  Prepared(const Prepared&) = delete;
  Prepared& operator=(const Prepared&) = delete;
  Prepared(Prepared&&) = default;
  Prepared& operator=(Prepared&&) = default;
  ~Prepared() = default;

  [[nodiscard]] int agent_count() const { return static_cast<int>(agents_.size()); }
  [[nodiscard]] int goal_count() const { return static_cast<int>(goals_.size()); }
  [[nodiscard]] int role_count() const { return static_cast<int>(roles_.size()); }
  [[nodiscard]] int class_count() const { return static_cast<int>(class_roles_.size()); }

  [[nodiscard]] const Organization& org() const { return *org_; }
  [[nodiscard]] const Agent& agent(int a) const { return *agents_[static_cast<std::size_t>(a)]; }
  [[nodiscard]] const GoalToAssign& goal(int g) const { return *goals_[static_cast<std::size_t>(g)]; }
  [[nodiscard]] const Role& role(int r) const { return *roles_[static_cast<std::size_t>(r)]; }

  [[nodiscard]] int agent_index(const AgentId& id) const;
  [[nodiscard]] int role_index(const RoleId& id) const;
  [[nodiscard]] int goal_index(GoalId id) const;

  [[nodiscard]] int goal_class(int g) const { return goal_class_[static_cast<std::size_t>(g)]; }
  // kNone, the pinned agent's index, or kPinnedAway.
  [[nodiscard]] int goal_pin(int g) const { return goal_pin_[static_cast<std::size_t>(g)]; }
  // The roles that can have a positive potential for goals of class c, in id order.
  [[nodiscard]] const std::vector<int>& class_roles(int c) const {
    return class_roles_[static_cast<std::size_t>(c)];
  }
  // True when `a` may pursue `g` at all as far as pins go.
  [[nodiscard]] bool pin_allows(int a, int g) const {
    const int pin = goal_pin(g);
    return pin == kNone || pin == a;
  }

  // potential(a, r, g) in [0, kScoreOne]; 0 when a role restriction forbids a the role.
  // Ignores pins (see pin_allows). Class-only potentials are cached; not thread-safe.
  [[nodiscard]] Score potential(int a, int r, int g) const;
  // True when potentials depend only on (agent, role, class of the goal).
  [[nodiscard]] bool class_only() const { return !params_potential_; }

  // The still-valid current assignment of g (first valid one in canonical order), or kNone.
  [[nodiscard]] int cur_agent(int g) const { return cur_agent_[static_cast<std::size_t>(g)]; }
  [[nodiscard]] int cur_role(int g) const { return cur_role_[static_cast<std::size_t>(g)]; }
  [[nodiscard]] int valid_current_count() const { return valid_current_count_; }

  // kPartial: the valid current assignments that are kept as they are (all of them, except
  // the ones that would break k or one-role, dropped in goal id order).
  [[nodiscard]] bool fixed(int g) const { return fixed_[static_cast<std::size_t>(g)] != 0; }
  [[nodiscard]] int fixed_load(int a) const { return fixed_load_[static_cast<std::size_t>(a)]; }
  [[nodiscard]] int fixed_role(int a) const { return fixed_role_[static_cast<std::size_t>(a)]; }

  [[nodiscard]] ReorgMode mode() const { return mode_; }
  [[nodiscard]] int capacity() const { return capacity_; }  // k, or the goal count without k
  [[nodiscard]] bool one_role() const { return one_role_; }
  [[nodiscard]] bool stability() const { return stability_; }
  [[nodiscard]] bool least_workload() const { return least_workload_; }

  // The ReorgResult of a complete set of picks (one per goal): assignments, unassignable and
  // the three criteria.
  [[nodiscard]] ReorgResult to_result(const std::vector<Pick>& picks, std::string solver) const;
  // Picks with every fixed goal placed and all others unassigned.
  [[nodiscard]] std::vector<Pick> fixed_picks() const;
  // ReorgProblem::rebalance on a complete set of picks (reorganizer.hpp); returns the moves made.
  int rebalance(std::vector<Pick>& picks) const;

 private:
  Prepared() = default;
  [[nodiscard]] Score compute_potential(int a, int r, const GoalToAssign& goal) const;
  [[nodiscard]] bool may_play(int a, int r) const;

  const ReorgProblem* problem_ = nullptr;
  const Organization* org_ = nullptr;
  bool params_potential_ = false;
  ReorgMode mode_ = ReorgMode::kFull;
  int capacity_ = 0;
  bool one_role_ = false;
  bool stability_ = true;
  bool least_workload_ = true;
  double balance_tolerance_ = 0.0;

  std::vector<const Agent*> agents_;
  std::vector<const GoalToAssign*> goals_;
  std::vector<std::uint64_t> goal_ids_;
  std::vector<const Role*> roles_;
  std::unordered_map<std::string_view, int> agent_by_id_;
  std::unordered_map<std::string_view, int> role_by_id_;

  std::vector<int> goal_class_;
  std::vector<int> goal_pin_;
  std::vector<std::vector<int>> class_roles_;
  std::vector<const GoalToAssign*> class_sample_;  // the lowest-id goal of each class

  std::vector<int> cur_agent_;
  std::vector<int> cur_role_;
  int valid_current_count_ = 0;
  std::vector<char> fixed_;
  std::vector<int> fixed_load_;
  std::vector<int> fixed_role_;

  mutable std::vector<Score> potential_cache_;       // class-only: [a][c][r], -1 = not computed
  mutable std::vector<std::int8_t> may_play_cache_;  // custom potentials: [a][r], -1 = unknown
};

// The solvers. Each returns one pick per goal (fixed goals included) that is optimal under the
// guarantee of reorganizer.hpp.
//
// solve_flow: without one_role_per_agent. `role_filter` (one entry per agent: kAnyRole, kNoRole,
// a role index or at_least_role(r)) restricts the roles an agent may use; the MIP uses it to finish its answer.
// `below` (branch and bound): when stage 1's oaf is below *below, stop there and return no
// picks (an empty vector), since the answer cannot beat the caller's incumbent.
[[nodiscard]] Result<std::vector<Pick>> solve_flow(const Prepared& p,
                                                   const std::vector<int>* role_filter = nullptr,
                                                   const Score* below = nullptr);
// The one-role solvers (reorganizer_bnb.cpp, reorganizer_mip.cpp): the picks, the proven oaf
// gap (0: optimal) and the work done. `work_limit`: flow solves (bnb) or GLPK nodes (mip).
struct OneRoleAnswer {
  std::vector<Pick> picks;
  Score gap = 0;
  std::int64_t work = 0;
};
[[nodiscard]] Result<OneRoleAnswer> solve_bnb(const Prepared& p, std::int64_t work_limit, bool dives = true);
[[nodiscard]] Result<OneRoleAnswer> solve_mip(const Prepared& p, std::int64_t work_limit);
[[nodiscard]] Result<std::vector<Pick>> solve_exhaustive(const Prepared& p);

}  // namespace cadre::reorg::detail
