// The reference solver: depth-first over every assignment set, for tests only.
//
// Each goal is either unassigned or given to an <agent, role>: the roles with the agent's best
// potential for it, or with one_role_per_agent every role with potential > 0 (a weaker role may
// be what lets an agent share one role between goals). A fixed goal (kPartial) has its one
// option. k and one-role are checked as choices are made; the lexicographic best leaf wins,
// the first one found among equals.
#include <algorithm>

#include "reorganizer_internal.hpp"

namespace cadre::reorg {
namespace detail {
namespace {

inline constexpr double kMaxCombinations = 5e6;

struct Option {
  int agent = kNone;
  int role = kNone;
  Score potential = 0;
  bool kept = false;
};

struct Value {
  Score oaf = -1;
  int kept = 0;
  std::int64_t workload = 0;
};

class Exhaustive {
 public:
  explicit Exhaustive(const Prepared& p) : p_(p) {}

  Result<std::vector<Pick>> run() {
    double combinations = 1.0;
    options_.resize(static_cast<std::size_t>(p_.goal_count()));
    for (int g = 0; g < p_.goal_count(); ++g) {
      auto& opts = options_[static_cast<std::size_t>(g)];
      if (p_.fixed(g)) {
        const int a = p_.cur_agent(g);
        const int r = p_.cur_role(g);
        opts.push_back(Option{a, r, p_.potential(a, r, g), true});
        continue;
      }
      opts.push_back(Option{});  // unassigned
      if (p_.goal_pin(g) != kPinnedAway) add_agent_options(g, opts);
      combinations *= static_cast<double>(opts.size());
      if (combinations > kMaxCombinations) {
        return fail(ErrorCode::kTooLarge, "reorganize_exhaustive: more than {} assignment sets",
                    kMaxCombinations);
      }
    }
    load_.assign(static_cast<std::size_t>(p_.agent_count()), 0);
    role_.assign(static_cast<std::size_t>(p_.agent_count()), kNone);
    choice_.assign(options_.size(), 0);
    best_choice_ = choice_;
    search(0, Value{0, 0, 0});
    std::vector<Pick> picks(options_.size());
    for (std::size_t g = 0; g < options_.size(); ++g) {
      const Option& o = options_[g][best_choice_[g]];
      picks[g] = Pick{o.agent, o.role, o.potential};
    }
    return picks;
  }

 private:
  void add_agent_options(int g, std::vector<Option>& opts) const {
    const auto& roles = p_.class_roles(p_.goal_class(g));
    for (int a = 0; a < p_.agent_count(); ++a) {
      if (!p_.pin_allows(a, g)) continue;
      Score best = 0;
      for (const int r : roles) best = std::max(best, p_.potential(a, r, g));
      if (best <= 0) continue;
      for (const int r : roles) {
        const Score s = p_.potential(a, r, g);
        if (s <= 0 || (!p_.one_role() && s != best)) continue;
        opts.push_back(Option{a, r, s, p_.cur_agent(g) == a && p_.cur_role(g) == r});
      }
    }
  }

  [[nodiscard]] bool better(const Value& v) const {
    if (v.oaf != best_.oaf) return v.oaf > best_.oaf;
    if (p_.stability() && v.kept != best_.kept) return v.kept > best_.kept;
    if (p_.least_workload() && v.workload != best_.workload) return v.workload < best_.workload;
    return false;
  }

  void search(std::size_t g, Value v) {
    if (g == options_.size()) {
      if (better(v)) {
        best_ = v;
        best_choice_ = choice_;
      }
      return;
    }
    const auto& opts = options_[g];
    for (std::size_t i = 0; i < opts.size(); ++i) {
      const Option& o = opts[i];
      choice_[g] = i;
      if (o.agent == kNone) {
        search(g + 1, v);
        continue;
      }
      auto& load = load_[static_cast<std::size_t>(o.agent)];
      auto& role = role_[static_cast<std::size_t>(o.agent)];
      if (load >= p_.capacity()) continue;
      if (p_.one_role() && load > 0 && role != o.role) continue;
      const int saved_role = role;
      role = o.role;
      Value next = v;
      next.oaf += o.potential;
      next.kept += o.kept ? 1 : 0;
      next.workload += 2 * std::int64_t{load} + 1;
      ++load;
      search(g + 1, next);
      --load;
      role = saved_role;
    }
  }

  const Prepared& p_;
  std::vector<std::vector<Option>> options_;
  std::vector<int> load_;
  std::vector<int> role_;
  std::vector<std::size_t> choice_;
  std::vector<std::size_t> best_choice_;
  Value best_;
};

}  // namespace

Result<std::vector<Pick>> solve_exhaustive(const Prepared& p) {
  Exhaustive solver(p);
  return solver.run();
}

}  // namespace detail

Result<ReorgResult> reorganize_exhaustive(const ReorgProblem& problem) {
  auto prepared = detail::Prepared::make(problem);
  if (!prepared) return std::unexpected(prepared.error());
  auto picks = detail::solve_exhaustive(*prepared);
  if (!picks) return std::unexpected(picks.error());
  return prepared->to_result(*picks, "exhaustive");
}

}  // namespace cadre::reorg
