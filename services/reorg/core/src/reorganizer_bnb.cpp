// The one-role solver (one_role_per_agent): depth-first branch and bound over the agents' roles,
// bounded by the flow solver.
//
// A node is a role filter: each agent is decided (one role index, or kNoRole) or free
// (kAnyRole). Its relaxation is solve_flow under that filter: free agents may use a different
// role for each goal group. The relaxation's answer is lexicographically at least as good as
// any completion on (oaf, kept, -workload): a completion's goals, each given to the same agent
// in its best role, form a relaxation solution with no less oaf; when the oaf is equal every
// role used was a best one, so the flow counts the same goals as kept (its keepable test
// compares potentials, not roles) and the loads are the same. So the relaxation's value is a
// valid bound and compared as a tuple, never scalarized. A relaxation in which every agent uses
// one role is the node's optimum.
//
// Branching: the agent the relaxation splits over roles whose split gains most, replaced by the
// first undecided agent b of its equivalence class. Agents are equivalent when they have the
// same potential for every (role, class), the same fixed load and role, the same number of
// other current goals per (class, role), and no pin names them (then any solution can be
// permuted among them without changing its value: goals of a class are interchangeable, the
// current ones of a (class, role) cell swapped with the other agent's); members are decided in
// index order and take roles in non-decreasing order, so only one solution of each symmetric
// set (the canonical one: roles sorted, an idle member counted with its predecessor's role) is
// searched. The class's undecided members carry a role filter at_least_role(m): in the
// relaxation they may use only roles >= m, which every canonical completion obeys, so the bound
// stays valid and is tighter. A member b is branched on in two: b takes the smallest role lo it
// may use (the later members lo or more), or no undecided member takes lo (all of them lo + 1 or
// more); this is branching on how many members take each role, one role at a time, and one
// relaxation bounds every larger role at once. The child whose roles the relaxation used goes
// first. An agent alone in its class gets one child per role it could use for some goal, the
// split agent's main role first. Roles another role dominates for the agent (no better on every
// class it may get, not its current role) are never tried.
//
// Incumbents before the search: dives (fix every split agent to its main role, solve again,
// until no agent is split) from the root relaxation and from the current assignment's roles.
//
// Work: one unit per flow solve; at `limit` the search stops and the gap is the largest bound of
// the nodes left minus the incumbent's oaf. Everything is in index order: deterministic.
#include <algorithm>
#include <map>
#include <tuple>

#include "reorganizer_internal.hpp"

namespace cadre::reorg::detail {
namespace {

// The lexicographic value of a set of picks (criteria 1-3 of reorganizer.hpp).
struct Value {
  Score oaf = 0;
  std::int64_t kept = 0;      // with stability: valid current assignments kept as they are
  std::int64_t neg_work = 0;  // with least_workload: -sum(load^2)
  auto operator<=>(const Value&) const = default;
};

struct Eval {
  std::vector<Pick> picks;
  Value value;
  int split = kNone;            // the agent to branch on; kNone: every agent has one role
  std::vector<int> main_role;   // per agent: the role carrying most of its potential, or kNone
  std::vector<int> split_agents;
  std::vector<Score> role_sum;  // [agent][role]: potential + 1 per goal
  bool pruned = false;          // stage 1 already fell below the incumbent's oaf: nothing else is set
};

struct Node {
  std::vector<int> filter;
  Value bound;  // the parent's relaxation value
};

class BranchAndBound {
 public:
  BranchAndBound(const Prepared& p, std::int64_t limit, bool dives)
      : p_(p), limit_(std::max<std::int64_t>(1, limit)), dives_(dives) {}

  Result<OneRoleAnswer> run() {
    const int agents = p_.agent_count();
    candidates();
    symmetry();
    std::vector<int> root(static_cast<std::size_t>(agents), kAnyRole);
    for (int a = 0; a < agents; ++a) {
      const auto i = static_cast<std::size_t>(a);
      if (p_.fixed_role(a) != kNone) {
        root[i] = p_.fixed_role(a);
      } else if (roles_[i].empty()) {
        root[i] = kNoRole;
      }
    }
    auto first = eval(root);
    if (!first) return std::unexpected(first.error());
    if (first->split == kNone) return answer(std::move(first->picks), 0);

    // Incumbents: a dive from the root, and one from the current roles (warm start).
    if (dives_) {
      if (auto ok = dive(root, *first); !ok) return std::unexpected(ok.error());
    }
    std::vector<int> warm = root;
    bool any_current = false;
    for (int g = 0; g < p_.goal_count(); ++g) {
      const int a = p_.cur_agent(g);
      if (a == kNone || warm[static_cast<std::size_t>(a)] != kAnyRole) continue;
      const int r = p_.cur_role(g);
      if (std::find(roles_[static_cast<std::size_t>(a)].begin(), roles_[static_cast<std::size_t>(a)].end(), r) ==
          roles_[static_cast<std::size_t>(a)].end()) {
        continue;
      }
      warm[static_cast<std::size_t>(a)] = r;
      any_current = true;
    }
    if (dives_ && any_current && work_ < limit_) {
      auto w = eval(warm);
      if (!w) return std::unexpected(w.error());
      if (auto ok = dive(warm, *w); !ok) return std::unexpected(ok.error());
    }

    std::vector<Node> stack;
    push_children(stack, root, *first);
    while (!stack.empty()) {
      Node node = std::move(stack.back());
      stack.pop_back();
      if (have_incumbent_ && !(incumbent_ < node.bound)) continue;
      if (work_ >= limit_) {
        stack.push_back(std::move(node));
        break;
      }
      auto e = eval(node.filter, have_incumbent_ ? &incumbent_.oaf : nullptr);
      if (!e) return std::unexpected(e.error());
      if (e->pruned || (have_incumbent_ && !(incumbent_ < e->value))) continue;
      if (e->split == kNone) {
        take(e->value, std::move(e->picks));
        continue;
      }
      push_children(stack, node.filter, *e);
    }
    if (!have_incumbent_) {  // without dives, stopped before any leaf: the root dive's answer
      if (auto ok = dive(root, *first); !ok) return std::unexpected(ok.error());
    }
    Score gap = 0;
    for (const Node& n : stack) {
      if (have_incumbent_ && !(incumbent_ < n.bound)) continue;
      gap = std::max(gap, n.bound.oaf - incumbent_.oaf);
    }
    CADRE_EXPECTS(have_incumbent_);  // a dive always ends with a feasible set
    return answer(std::move(best_), gap);
  }

 private:
  Result<OneRoleAnswer> answer(std::vector<Pick> picks, Score gap) const {
    return OneRoleAnswer{.picks = std::move(picks), .gap = gap, .work = work_};
  }

  // roles_[a]: the roles agent a could use for some goal it may be given, in index order.
  void candidates() {
    const int agents = p_.agent_count();
    roles_.assign(static_cast<std::size_t>(agents), {});
    std::vector<char> usable(static_cast<std::size_t>(p_.role_count()));
    for (int a = 0; a < agents; ++a) {
      if (p_.capacity() - p_.fixed_load(a) <= 0) continue;
      std::fill(usable.begin(), usable.end(), 0);
      std::vector<char> class_seen(static_cast<std::size_t>(p_.class_count()), 0);
      for (int g = 0; g < p_.goal_count(); ++g) {
        if (p_.fixed(g) || !p_.pin_allows(a, g) || p_.goal_pin(g) == kPinnedAway) continue;
        const auto c = static_cast<std::size_t>(p_.goal_class(g));
        if (p_.class_only()) {
          if (class_seen[c] != 0) continue;
          class_seen[c] = 1;
        }
        for (const int r : p_.class_roles(p_.goal_class(g))) {
          if (p_.fixed_role(a) != kNone && p_.fixed_role(a) != r) continue;
          if (usable[static_cast<std::size_t>(r)] == 0 && p_.potential(a, r, g) > 0)
            usable[static_cast<std::size_t>(r)] = 1;
        }
      }
      for (int r = 0; r < p_.role_count(); ++r) {
        if (usable[static_cast<std::size_t>(r)] != 0) roles_[static_cast<std::size_t>(a)].push_back(r);
      }
      if (p_.class_only()) drop_dominated(a, class_seen);
    }
  }

  // A role that is no better than another for every class the agent may get goals of (and is
  // not its current role for some goal, which stability would count) never needs to be tried:
  // switching to the other keeps every goal at no less potential and the same loads. Of equal
  // roles the smallest index stays.
  void drop_dominated(int a, const std::vector<char>& classes) {
    auto& roles = roles_[static_cast<std::size_t>(a)];
    if (roles.size() < 2) return;
    std::vector<int> sample(static_cast<std::size_t>(p_.class_count()), kNone);
    std::vector<char> current(static_cast<std::size_t>(p_.role_count()), 0);
    for (int g = 0; g < p_.goal_count(); ++g) {
      auto& s = sample[static_cast<std::size_t>(p_.goal_class(g))];
      if (s == kNone) s = g;
      if (p_.cur_agent(g) == a) current[static_cast<std::size_t>(p_.cur_role(g))] = 1;
    }
    auto pot = [&](int r, int c) { return p_.potential(a, r, sample[static_cast<std::size_t>(c)]); };
    // x dominates y: no worse on every class; strictly better somewhere, or equal with a lower index.
    auto dominates = [&](int x, int y) {
      bool better = false;
      for (int c = 0; c < p_.class_count(); ++c) {
        if (classes[static_cast<std::size_t>(c)] == 0) continue;
        const Score px = pot(x, c);
        const Score py = pot(y, c);
        if (px < py) return false;
        better = better || px > py;
      }
      return better || x < y;
    };
    std::vector<int> kept;
    for (const int y : roles) {
      const bool dominated = current[static_cast<std::size_t>(y)] == 0 &&
                             std::any_of(roles.begin(), roles.end(), [&](int x) { return x != y && dominates(x, y); });
      if (!dominated) kept.push_back(y);
    }
    roles = std::move(kept);
  }

  // sym_next_[a] / sym_prev_[a]: the next and previous member of a's equivalence class (kNone).
  void symmetry() {
    const int agents = p_.agent_count();
    sym_prev_.assign(static_cast<std::size_t>(agents), kNone);
    sym_next_.assign(static_cast<std::size_t>(agents), kNone);
    sym_first_.resize(static_cast<std::size_t>(agents));
    for (int a = 0; a < agents; ++a) sym_first_[static_cast<std::size_t>(a)] = a;
    if (!p_.class_only()) return;
    // Pins name one agent: a pin target is like no other.
    std::vector<char> plain(static_cast<std::size_t>(agents), 1);
    for (int g = 0; g < p_.goal_count(); ++g) {
      if (p_.goal_pin(g) >= 0) plain[static_cast<std::size_t>(p_.goal_pin(g))] = 0;
    }
    // What an agent currently has, beyond its potentials: its fixed load and role, and its
    // other current goals counted per (class, role). Agents equal in all of it can swap whole
    // solutions without changing oaf, kept or workload (goals of a class are interchangeable).
    const auto cells = static_cast<std::size_t>(p_.class_count()) * static_cast<std::size_t>(p_.role_count());
    std::vector<Score> current(static_cast<std::size_t>(agents) * cells, 0);
    for (int g = 0; g < p_.goal_count(); ++g) {
      const int a = p_.cur_agent(g);
      if (a == kNone || p_.fixed(g)) continue;
      const auto cell = static_cast<std::size_t>(p_.goal_class(g)) * static_cast<std::size_t>(p_.role_count()) +
                        static_cast<std::size_t>(p_.cur_role(g));
      ++current[static_cast<std::size_t>(a) * cells + cell];
    }
    // A sample goal per class (any goal of it; potentials are class-only).
    std::vector<int> sample(static_cast<std::size_t>(p_.class_count()), kNone);
    for (int g = 0; g < p_.goal_count(); ++g) {
      auto& s = sample[static_cast<std::size_t>(p_.goal_class(g))];
      if (s == kNone) s = g;
    }
    std::map<std::vector<Score>, int> last_of;  // signature -> last member so far
    for (int a = 0; a < agents; ++a) {
      if (plain[static_cast<std::size_t>(a)] == 0) continue;
      std::vector<Score> sig;
      for (int c = 0; c < p_.class_count(); ++c) {
        for (const int r : p_.class_roles(c)) sig.push_back(p_.potential(a, r, sample[static_cast<std::size_t>(c)]));
      }
      sig.push_back(p_.fixed_load(a));
      sig.push_back(p_.fixed_role(a));
      const auto from = current.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(a) * cells);
      sig.insert(sig.end(), from, from + static_cast<std::ptrdiff_t>(cells));
      const auto [it, inserted] = last_of.emplace(std::move(sig), a);
      if (!inserted) {
        sym_prev_[static_cast<std::size_t>(a)] = it->second;
        sym_next_[static_cast<std::size_t>(it->second)] = a;
        sym_first_[static_cast<std::size_t>(a)] = sym_first_[static_cast<std::size_t>(it->second)];
        it->second = a;
      }
    }
  }

  // `below`: the incumbent's oaf; a node whose stage-1 oaf is lower comes back `pruned`.
  Result<Eval> eval(const std::vector<int>& filter, const Score* below = nullptr) {
    ++work_;
    auto picks = solve_flow(p_, &filter, below);
    if (!picks) return std::unexpected(picks.error());
    const int agents = p_.agent_count();
    Eval e;
    if (static_cast<int>(picks->size()) != p_.goal_count()) {
      e.pruned = true;
      return e;
    }
    e.picks = std::move(*picks);
    // Per agent: goals, potential per role, roles used.
    std::vector<std::int64_t> load(static_cast<std::size_t>(agents), 0);
    std::vector<int> first_role(static_cast<std::size_t>(agents), kNone);
    std::vector<char> split(static_cast<std::size_t>(agents), 0);
    auto& role_sum = e.role_sum;
    role_sum.assign(static_cast<std::size_t>(agents) * static_cast<std::size_t>(p_.role_count()), 0);
    for (int g = 0; g < p_.goal_count(); ++g) {
      const Pick& pk = e.picks[static_cast<std::size_t>(g)];
      if (pk.agent == kNone) continue;
      const auto a = static_cast<std::size_t>(pk.agent);
      e.value.oaf += pk.potential;
      if (p_.stability() && p_.cur_agent(g) == pk.agent && p_.cur_role(g) == pk.role) ++e.value.kept;
      ++load[a];
      role_sum[a * static_cast<std::size_t>(p_.role_count()) + static_cast<std::size_t>(pk.role)] += pk.potential + 1;
      if (first_role[a] == kNone) {
        first_role[a] = pk.role;
      } else if (first_role[a] != pk.role) {
        split[a] = 1;
      }
    }
    if (p_.least_workload()) {
      for (const std::int64_t l : load) e.value.neg_work -= l * l;
    }
    e.main_role.assign(static_cast<std::size_t>(agents), kNone);
    Score most = -1;
    for (int a = 0; a < agents; ++a) {
      const auto i = static_cast<std::size_t>(a);
      Score top = 0;
      for (int r = 0; r < p_.role_count(); ++r) {
        const Score s = role_sum[i * static_cast<std::size_t>(p_.role_count()) + static_cast<std::size_t>(r)];
        if (s > top) {
          top = s;
          e.main_role[i] = r;
        }
      }
      if (split[i] == 0) continue;
      e.split_agents.push_back(a);
      // Branch where splitting gains most: the agent's relaxed potential minus the best it could
      // get for the same goals in one role.
      const Score loss = split_loss(e, a);
      if (loss > most) {
        most = loss;
        e.split = a;
      }
    }
    return e;
  }

  [[nodiscard]] Score split_loss(const Eval& e, int a) const {
    Score relaxed = 0;
    std::vector<int> goals;
    for (int g = 0; g < p_.goal_count(); ++g) {
      const Pick& pk = e.picks[static_cast<std::size_t>(g)];
      if (pk.agent != a) continue;
      relaxed += pk.potential;
      goals.push_back(g);
    }
    Score one = 0;
    for (const int r : roles_[static_cast<std::size_t>(a)]) {
      Score sum = 0;
      for (const int g : goals) sum += p_.potential(a, r, g);
      one = std::max(one, sum);
    }
    return relaxed - one;
  }

  void take(const Value& v, std::vector<Pick> picks) {
    if (have_incumbent_ && !(incumbent_ < v)) return;
    have_incumbent_ = true;
    incumbent_ = v;
    best_ = std::move(picks);
  }

  // Fixes every split agent to its main role until the relaxation gives every agent one role.
  Result<void> dive(std::vector<int> filter, Eval e) {
    for (;;) {
      if (e.split == kNone) {
        take(e.value, std::move(e.picks));
        return {};
      }
      for (const int a : e.split_agents) filter[static_cast<std::size_t>(a)] = e.main_role[static_cast<std::size_t>(a)];
      auto next = eval(filter);
      if (!next) return std::unexpected(next.error());
      e = std::move(*next);
    }
  }

  void push_children(std::vector<Node>& stack, const std::vector<int>& filter, const Eval& e) {
    // The first undecided member of the split agent's class (members are decided in order).
    int b = sym_first_[static_cast<std::size_t>(e.split)];
    while (!role_free(filter[static_cast<std::size_t>(b)])) b = next_member(b);
    int min_role = 0;
    if (const int prev = sym_prev_[static_cast<std::size_t>(b)]; prev != kNone) {
      min_role = std::max(0, filter[static_cast<std::size_t>(prev)]);
    }
    const auto bi = static_cast<std::size_t>(b);
    const bool member = sym_prev_[bi] != kNone || sym_next_[bi] != kNone;
    if (member) {
      // The smallest role b may take, and whether any larger one remains.
      int lo = kNone;
      int next = kNone;
      for (const int r : roles_[bi]) {
        if (r < min_role || !role_allowed(filter[bi], r)) continue;
        if (lo == kNone) {
          lo = r;
        } else if (next == kNone) {
          next = r;
        }
      }
      if (lo == kNone) return;
      Node take{filter, e.value};  // b takes lo; the later members lo or more
      take.filter[bi] = lo;
      for (int x = next_member_or_none(b); x != kNone; x = next_member_or_none(x)) {
        take.filter[static_cast<std::size_t>(x)] = at_least_role(lo);
      }
      if (next == kNone) {
        stack.push_back(std::move(take));
        return;
      }
      Node skip{filter, e.value};  // no undecided member takes lo
      for (int x = b; x != kNone; x = next_member_or_none(x)) skip.filter[static_cast<std::size_t>(x)] = at_least_role(next);
      // The relaxation's use of lo by the class's undecided members decides which goes first.
      Score used = 0;
      for (int x = b; x != kNone; x = next_member_or_none(x)) used += role_sum_of(e, static_cast<std::size_t>(x), lo);
      if (used > 0) {
        stack.push_back(std::move(skip));
        stack.push_back(std::move(take));
      } else {
        stack.push_back(std::move(take));
        stack.push_back(std::move(skip));
      }
      return;
    }
    // Children in search order: the split agent's roles by the potential it gave them, then the
    // rest by index; pushed in reverse so the first is explored first.
    std::vector<std::pair<Score, int>> order;
    const auto s = static_cast<std::size_t>(e.split);
    for (const int r : roles_[static_cast<std::size_t>(b)]) {
      if (r < min_role) continue;
      order.emplace_back(-role_sum_of(e, s, r), r);
    }
    std::sort(order.begin(), order.end());
    for (auto it = order.rbegin(); it != order.rend(); ++it) {
      Node child{filter, e.value};
      child.filter[static_cast<std::size_t>(b)] = it->second;
      // The class's undecided members come later and take no smaller role: their relaxation
      // may use only roles from this one up (a tighter bound, same canonical solutions).
      for (int x = next_member_or_none(b); x != kNone; x = next_member_or_none(x)) {
        child.filter[static_cast<std::size_t>(x)] = at_least_role(it->second);
      }
      stack.push_back(std::move(child));
    }
  }

  [[nodiscard]] Score role_sum_of(const Eval& e, std::size_t a, int r) const {
    return e.role_sum[a * static_cast<std::size_t>(p_.role_count()) + static_cast<std::size_t>(r)];
  }

  // The next member of a's equivalence class after a, in index order.
  [[nodiscard]] int next_member(int a) const {
    const int x = next_member_or_none(a);
    CADRE_EXPECTS(x != kNone);  // a decided member always has an undecided one after it here
    return x;
  }
  [[nodiscard]] int next_member_or_none(int a) const { return sym_next_[static_cast<std::size_t>(a)]; }

  const Prepared& p_;
  std::int64_t limit_;
  bool dives_;
  std::int64_t work_ = 0;
  std::vector<std::vector<int>> roles_;
  std::vector<int> sym_prev_;
  std::vector<int> sym_next_;
  std::vector<int> sym_first_;
  bool have_incumbent_ = false;
  Value incumbent_;
  std::vector<Pick> best_;
};

}  // namespace

Result<OneRoleAnswer> solve_bnb(const Prepared& p, std::int64_t work_limit, bool dives) {
  BranchAndBound solver(p, work_limit, dives);
  return solver.run();
}

}  // namespace cadre::reorg::detail
