// The MIP solver (one_role_per_agent, OneRoleMethod::kGlpk, kept for comparison with the branch
// and bound of reorganizer_bnb.cpp): GLPK branch-and-cut chooses each agent's role; the flow
// solver, restricted to those roles, then places the goals. Its search is limited in GLPK
// branch-and-bound nodes (counted in a callback), never in time.
//
// Model (goals grouped as in the flow solver, so interchangeable goals are one integer count):
//   x[a,r,grp]  integer, goals of group grp that agent a pursues in role r (a "keep" copy counts
//               the group's goals currently on <a, r>, when stability is on)
//   y[a,r]      binary, agent a plays r;  sum_r y[a,r] <= 1;  x[a,r,grp] <= ub * y[a,r]
//   w[a,j]      binary, the j-th unit of a's load (cost 2(base+j)-1, convex, so filled in order)
//   sum_{a,r} x[a,r,grp] <= |grp|;  sum x[a,..] = sum_j w[a,j] (or <= room without workload)
// Objective (minimize), integer weights so that each criterion dominates the next:
//   -M1 * potential/d per goal - M2 per kept goal + workload units,
//   M2 = workload range + 1, M1 = M2 * (keepable + 1), d = gcd of the potentials.
// Every coefficient is an integer and the whole objective range stays below 2^53, so doubles
// hold it exactly and GLPK rounds its bounds to integers; the pruning tolerance is set below
// half a unit. kTooLarge beyond that.
//
// Why the flow afterwards: GLPK's simplex has relative tolerances, so at large weights the
// lower criteria are its weakest part. Given the roles, the flow solver is exact, so it repairs
// any slack in kept or workload for that choice of roles and fixes the tie rules.
#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <unordered_map>

#include <glpk.h>

#include "reorganizer_internal.hpp"

namespace cadre::reorg::detail {
namespace {

inline constexpr double kExactDoubleLimit = 9007199254740992.0;  // 2^53
inline constexpr std::size_t kMaxColumns = 200'000;

struct NodeBudget {
  std::int64_t limit = 0;
  std::int64_t nodes = 0;
};

void count_nodes(glp_tree* tree, void* info) {
  auto* budget = static_cast<NodeBudget*>(info);
  if (glp_ios_reason(tree) == GLP_ISELECT && ++budget->nodes > budget->limit) glp_ios_terminate(tree);
}

struct ProbDeleter {
  void operator()(glp_prob* p) const { glp_delete_prob(p); }
};

struct Column {
  enum class Kind : std::uint8_t { kFree, kKeep, kRole, kUnit } kind;
  int agent;
  int role;
  int group;
  double lb;
  double ub;
  std::int64_t cost;  // before weighting: potential/d (x), or the workload unit cost (w)
};

class MipSolver {
 public:
  MipSolver(const Prepared& p, std::int64_t work_limit) : p_(p) { budget_.limit = std::max<std::int64_t>(1, work_limit); }

  Result<OneRoleAnswer> run() {
    build_groups();
    build_columns();
    std::vector<int> filter(static_cast<std::size_t>(p_.agent_count()), kNoRole);
    for (int a = 0; a < p_.agent_count(); ++a) {
      if (p_.fixed_role(a) != kNone) filter[static_cast<std::size_t>(a)] = p_.fixed_role(a);
    }
    if (x_count_ > 0) {
      if (columns_.size() > kMaxColumns) {
        return fail(ErrorCode::kTooLarge, "reorganize: the one-role MIP would have {} columns (limit {})",
                    columns_.size(), kMaxColumns);
      }
      auto roles = solve();
      if (!roles) return std::unexpected(roles.error());
      for (int a = 0; a < p_.agent_count(); ++a) {
        const int r = (*roles)[static_cast<std::size_t>(a)];
        if (r != kNone) filter[static_cast<std::size_t>(a)] = r;
      }
    }
    auto picks = solve_flow(p_, &filter);
    if (!picks) return std::unexpected(picks.error());
    return OneRoleAnswer{.picks = std::move(*picks), .gap = 0, .work = budget_.nodes};
  }

 private:
  struct Group {
    std::vector<int> goals;
    int pin = kNone;
  };

  void build_groups() {
    std::unordered_map<std::int64_t, int> by_key;
    const std::int64_t pin_span = p_.agent_count() + 1;
    for (int g = 0; g < p_.goal_count(); ++g) {
      if (p_.fixed(g) || p_.goal_pin(g) == kPinnedAway) continue;
      int gi = static_cast<int>(groups_.size());
      if (p_.class_only()) {
        const std::int64_t key = std::int64_t{p_.goal_class(g)} * pin_span + (p_.goal_pin(g) + 1);
        gi = by_key.emplace(key, gi).first->second;
      }
      if (gi == static_cast<int>(groups_.size()))
        groups_.push_back(Group{.goals = {}, .pin = p_.goal_pin(g)});
      groups_[static_cast<std::size_t>(gi)].goals.push_back(g);
    }
  }

  void build_columns() {
    const int agents = p_.agent_count();
    std::vector<Score> potentials;
    room_.assign(static_cast<std::size_t>(agents), 0);
    units_.assign(static_cast<std::size_t>(agents), 0);
    std::vector<char> reachable(groups_.size());
    for (int a = 0; a < agents; ++a) {
      const int room = std::max(0, p_.capacity() - p_.fixed_load(a));
      room_[static_cast<std::size_t>(a)] = room;
      if (room == 0) continue;
      std::fill(reachable.begin(), reachable.end(), 0);
      for (int r = 0; r < p_.role_count(); ++r) {
        if (p_.fixed_role(a) != kNone && p_.fixed_role(a) != r) continue;
        bool any = false;
        for (int gi = 0; gi < static_cast<int>(groups_.size()); ++gi) {
          const Group& gr = groups_[static_cast<std::size_t>(gi)];
          if (gr.pin != kNone && gr.pin != a) continue;
          const Score s = p_.potential(a, r, gr.goals.front());
          if (s <= 0) continue;
          const auto size = static_cast<int>(gr.goals.size());
          int keep = 0;
          if (p_.stability()) {
            for (const int g : gr.goals) keep += p_.cur_agent(g) == a && p_.cur_role(g) == r ? 1 : 0;
          }
          if (keep > 0) {
            columns_.push_back(
                Column{Column::Kind::kKeep, a, r, gi, 0, static_cast<double>(std::min(keep, room)), s});
            keep_total_ += std::min(keep, room);
          }
          columns_.push_back(
              Column{Column::Kind::kFree, a, r, gi, 0, static_cast<double>(std::min(size, room)), s});
          potentials.push_back(s);
          ++x_count_;
          any = true;
          reachable[static_cast<std::size_t>(gi)] = 1;
        }
        if (any) {
          const bool forced = p_.fixed_role(a) == r;
          columns_.push_back(Column{Column::Kind::kRole, a, r, kNone, forced ? 1.0 : 0.0, 1.0, 0});
        }
      }
      std::int64_t goals = 0;  // goals this agent could take at all
      for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
        if (reachable[gi] != 0) goals += static_cast<std::int64_t>(groups_[gi].goals.size());
      }
      units_[static_cast<std::size_t>(a)] = static_cast<int>(std::min<std::int64_t>(room, goals));
    }
    gcd_ = 0;
    for (const Score s : potentials) gcd_ = std::gcd(gcd_, s);
    if (gcd_ == 0) gcd_ = 1;
  }

  // Returns the role chosen for each agent (kNone: none).
  Result<std::vector<int>> solve() {
    const int agents = p_.agent_count();
    // Workload units.
    // The variable part of the workload, sum((base + l)^2 - base^2), is at most
    // sum_a(units) bounded, and also at most G^2 + 2 * max(base) * G for the G goals to place.
    double workload_range = 0.0;
    if (p_.least_workload()) {
      double by_units = 0.0;
      std::int64_t max_base = 0;
      for (int a = 0; a < agents; ++a) {
        const int n = units_[static_cast<std::size_t>(a)];
        const std::int64_t base = p_.fixed_load(a);
        for (int j = 1; j <= n; ++j) {
          columns_.push_back(Column{Column::Kind::kUnit, a, kNone, kNone, 0, 1, 2 * (base + j) - 1});
        }
        by_units += static_cast<double>((base + n) * (base + n) - base * base);
        if (n > 0) max_base = std::max(max_base, base);
      }
      double placed = 0.0;
      for (const Group& gr : groups_) placed += static_cast<double>(gr.goals.size());
      workload_range = std::min(by_units, placed * placed + 2.0 * static_cast<double>(max_base) * placed);
    }
    const double m2 = workload_range + 1.0;
    const double m1 = p_.stability() ? m2 * (static_cast<double>(keep_total_) + 1.0) : m2;
    double max_p = 0.0;
    for (const Column& c : columns_) {
      if (c.kind == Column::Kind::kFree || c.kind == Column::Kind::kKeep) {
        max_p = std::max(max_p, static_cast<double>(c.cost / gcd_));
      }
    }
    double goals_total = 0.0;
    for (const Group& gr : groups_) goals_total += static_cast<double>(gr.goals.size());
    const double range = goals_total * max_p * m1 + static_cast<double>(keep_total_) * m2 + m2;
    if (!(range < kExactDoubleLimit)) {
      return fail(ErrorCode::kTooLarge, "reorganize: the one-role objective needs {:.3g} > 2^53 units",
                  range);
    }

    std::unique_ptr<glp_prob, ProbDeleter> lp(glp_create_prob());
    glp_set_obj_dir(lp.get(), GLP_MIN);
    glp_add_cols(lp.get(), static_cast<int>(columns_.size()));
    std::vector<int> role_col(static_cast<std::size_t>(agents) * static_cast<std::size_t>(p_.role_count()),
                              0);
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      const Column& c = columns_[i];
      const int j = static_cast<int>(i) + 1;
      glp_set_col_kind(lp.get(), j, GLP_IV);
      glp_set_col_bnds(lp.get(), j, c.lb == c.ub ? GLP_FX : GLP_DB, c.lb, c.ub);
      double coef = 0.0;
      switch (c.kind) {
        case Column::Kind::kFree:
          coef = -static_cast<double>(c.cost / gcd_) * m1;
          break;
        case Column::Kind::kKeep:
          coef = -static_cast<double>(c.cost / gcd_) * m1 - m2;
          break;
        case Column::Kind::kRole:
          coef = 0.0;
          role_col[static_cast<std::size_t>(c.agent) * static_cast<std::size_t>(p_.role_count()) +
                   static_cast<std::size_t>(c.role)] = j;
          break;
        case Column::Kind::kUnit:
          coef = static_cast<double>(c.cost);
          break;
      }
      glp_set_obj_coef(lp.get(), j, coef);
    }

    std::vector<int> ia{0};
    std::vector<int> ja{0};
    std::vector<double> ar{0.0};
    auto add_row = [&](int type, double ub, const std::vector<std::pair<int, double>>& terms) {
      const int i = glp_add_rows(lp.get(), 1);
      glp_set_row_bnds(lp.get(), i, type, type == GLP_FX ? ub : 0.0, ub);
      for (const auto& [j, v] : terms) {
        ia.push_back(i);
        ja.push_back(j);
        ar.push_back(v);
      }
    };
    // x <= ub * y, and the per-agent and per-group sums.
    std::vector<std::vector<std::pair<int, double>>> agent_terms(static_cast<std::size_t>(agents));
    std::vector<std::vector<std::pair<int, double>>> group_terms(groups_.size());
    std::vector<std::vector<std::pair<int, double>>> role_terms(static_cast<std::size_t>(agents));
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      const Column& c = columns_[i];
      const int j = static_cast<int>(i) + 1;
      const auto a = static_cast<std::size_t>(c.agent);
      switch (c.kind) {
        case Column::Kind::kFree:
        case Column::Kind::kKeep: {
          const int y =
              role_col[a * static_cast<std::size_t>(p_.role_count()) + static_cast<std::size_t>(c.role)];
          add_row(GLP_UP, 0.0, {{j, 1.0}, {y, -c.ub}});
          agent_terms[a].emplace_back(j, 1.0);
          group_terms[static_cast<std::size_t>(c.group)].emplace_back(j, 1.0);
          break;
        }
        case Column::Kind::kRole:
          role_terms[a].emplace_back(j, 1.0);
          break;
        case Column::Kind::kUnit:
          agent_terms[a].emplace_back(j, -1.0);
          break;
      }
    }
    for (std::size_t a = 0; a < role_terms.size(); ++a) {
      if (role_terms[a].size() > 1) add_row(GLP_UP, 1.0, role_terms[a]);
    }
    for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
      if (!group_terms[gi].empty())
        add_row(GLP_UP, static_cast<double>(groups_[gi].goals.size()), group_terms[gi]);
    }
    for (std::size_t a = 0; a < agent_terms.size(); ++a) {
      if (agent_terms[a].empty()) continue;
      if (p_.least_workload()) {
        add_row(GLP_FX, 0.0, agent_terms[a]);
      } else {
        add_row(GLP_UP, static_cast<double>(room_[a]), agent_terms[a]);
      }
    }
    glp_load_matrix(lp.get(), static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());

    glp_iocp parm;
    glp_init_iocp(&parm);
    parm.msg_lev = GLP_MSG_OFF;
    parm.presolve = GLP_ON;
    parm.mip_gap = 0.0;
    parm.tol_int = 1e-9;
    parm.tol_obj = std::min(1e-7, 0.25 / (1.0 + range));  // prune only what is worse by a unit
    parm.cb_func = count_nodes;
    parm.cb_info = &budget_;
    const int rc = glp_intopt(lp.get(), &parm);
    if (rc == GLP_ESTOP) {
      return fail(ErrorCode::kTooLarge, "reorganize: the one-role MIP did not finish within {} nodes",
                  budget_.limit);
    }
    if (rc != 0 || glp_mip_status(lp.get()) != GLP_OPT) {
      return fail(ErrorCode::kInternal, "reorganize: GLPK failed (glp_intopt {}, status {})", rc,
                  glp_mip_status(lp.get()));
    }
    std::vector<int> roles(static_cast<std::size_t>(agents), kNone);
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      const Column& c = columns_[i];
      if (c.kind != Column::Kind::kRole) continue;
      if (glp_mip_col_val(lp.get(), static_cast<int>(i) + 1) > 0.5)
        roles[static_cast<std::size_t>(c.agent)] = c.role;
    }
    return roles;
  }

  const Prepared& p_;
  std::vector<Group> groups_;
  std::vector<Column> columns_;
  std::vector<int> room_;
  std::vector<int> units_;  // per agent: workload units (0 without room or without columns)
  std::int64_t keep_total_ = 0;
  std::int64_t x_count_ = 0;
  Score gcd_ = 1;
  NodeBudget budget_;
};

}  // namespace

Result<OneRoleAnswer> solve_mip(const Prepared& p, std::int64_t work_limit) {
  MipSolver solver(p, work_limit);
  return solver.run();
}

}  // namespace cadre::reorg::detail
