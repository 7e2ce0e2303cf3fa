// The flow solver (no one_role_per_agent): two min-cost flows with LEMON's NetworkSimplex.
//
// Network. Interchangeable goals form one group node (class-only potentials: same class and
// same pin; a parameter-dependent potential makes every goal its own group). A group's supply
// is its goal count. Arcs: group -> agent for every agent with best potential p > 0 for it
// (a "keep" arc, capacity = the group's goals currently and still keepably on that agent, cost
// -(p*M + 1), and a "free" arc, cost -p*M, where M = keepable count + 1, so the total keep
// bonus stays below one Score unit); group -> sink (cost 0: the goal stays unassigned);
// agent -> sink (capacity k minus the fixed load). Stage 1 is then exactly criteria 1 and 2.
//
// Stage 2 (least_workload). The flows optimal for stage 1 are exactly those that agree with
// complementary slackness for stage 1's node potentials: arcs with non-zero reduced cost are
// fixed at their stage-1 flow, the others are free. On that face a second NetworkSimplex
// minimizes sum(load^2) with the convex cost written as unit arcs agent -> sink of cost
// 2*load - 1. Goals may also leave the face through a zero-reduced-cost bypass (equal oaf with
// fewer goals lowers the workload), so bypass arcs stay free when their reduced cost is 0.
// Only agents whose load can change on the face get unit arcs (sink arc and some group arc
// with reduced cost 0), each at most up to what can flow into it, and only up to a level L; the
// rest of an agent's range is one arc of cost 2L+1, a lower bound of the true marginals. If no
// agent ends above L+1 the modelled and true costs agree on the answer, which is then optimal;
// otherwise L doubles. L never needs to pass the largest stage-1 load: if an optimum had an
// agent above it, the difference from the stage-1 flow would hold a zero-cost path taking a
// unit from that agent to one below its stage-1 load, or out through a bypass, and either
// lowers sum(load^2) (strictly), a contradiction. So the round at that L is exact without an
// overflow arc. Usually the first L (mean load + 2) already suffices.
//
// Without binding capacities only arcs to each group's top agents are built (see build_stage1).
//
// Complexity: two NetworkSimplex runs on O(groups x agents + goals + agents) arcs; building the
// groups is O(G log) and every per-goal step is linear.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <unordered_map>
#include <utility>

#include <lemon/network_simplex.h>
#include <lemon/smart_graph.h>

#include "reorganizer_internal.hpp"

namespace cadre::reorg::detail {
namespace {

using Graph = lemon::SmartDigraph;
using Simplex = lemon::NetworkSimplex<Graph, std::int64_t, std::int64_t>;

// About 4 GB of network; a parameter-dependent potential at 1,000 agents x 10,000 goals needs
// 10^7 arcs, which fits. LEMON numbers arcs with int, so this also stays far below 2^31.
inline constexpr std::size_t kMaxArcs = 40'000'000;

enum class ArcKind : std::uint8_t { kKeep, kFree, kBypass, kSink };

struct ArcInfo {
  ArcKind kind;
  int group;  // kKeep, kFree, kBypass
  int agent;  // kKeep, kFree, kSink
  std::int64_t cap;
  std::int64_t cost;
  Score p;   // kKeep, kFree: best potential of the agent for the group
  int role;  // kKeep, kFree: smallest best role
};

struct Best {
  Score p = 0;
  int role = kNone;
};

struct Group {
  std::vector<int> goals;  // in id order
  int pin = kNone;
};

// A network as plain data: nodes are numbered groups, then agents, then the sink; arcs are
// numbered in the order they are added.
struct Network {
  struct Arc {
    int from;
    int to;
    std::int64_t cap;
    std::int64_t cost;
  };
  std::vector<Arc> arcs;
  std::vector<std::int64_t> supply;  // per node

  explicit Network(int node_count, std::size_t arc_hint) : supply(static_cast<std::size_t>(node_count), 0) {
    arcs.reserve(arc_hint);
  }
  int add_arc(int from, int to, std::int64_t capacity, std::int64_t unit_cost) {
    arcs.push_back(Arc{from, to, capacity, unit_cost});
    return static_cast<int>(arcs.size()) - 1;
  }
};

struct Solution {
  std::vector<std::int64_t> flow;       // per arc
  std::vector<std::int64_t> potential;  // per node (LEMON's duals)
};

// The one place that talks to LEMON. The maps are created once the graph is complete.
// g++ 12 with sanitizers reports a false -Wmaybe-uninitialized inside LEMON's addNode/addArc
// (they push a default NodeT/ArcT and fill it after), so that warning is off for this function.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
Result<Solution> solve_network(const Network& net) {
  Graph graph;
  graph.reserveNode(static_cast<int>(net.supply.size()));
  graph.reserveArc(static_cast<int>(net.arcs.size()));
  std::vector<Graph::Node> nodes;
  nodes.reserve(net.supply.size());
  for (std::size_t i = 0; i < net.supply.size(); ++i) nodes.push_back(graph.addNode());
  std::vector<Graph::Arc> arcs;
  arcs.reserve(net.arcs.size());
  for (const auto& a : net.arcs) {
    arcs.push_back(
        graph.addArc(nodes[static_cast<std::size_t>(a.from)], nodes[static_cast<std::size_t>(a.to)]));
  }
  Graph::ArcMap<std::int64_t> cap(graph);
  Graph::ArcMap<std::int64_t> cost(graph);
  Graph::NodeMap<std::int64_t> supply(graph);
  for (std::size_t i = 0; i < arcs.size(); ++i) {
    cap[arcs[i]] = net.arcs[i].cap;
    cost[arcs[i]] = net.arcs[i].cost;
  }
  for (std::size_t i = 0; i < nodes.size(); ++i) supply[nodes[i]] = net.supply[i];
  Simplex simplex(graph);
  simplex.upperMap(cap).costMap(cost).supplyMap(supply);
  if (simplex.run() != Simplex::OPTIMAL)
    return fail(ErrorCode::kInternal, "reorganize: min-cost flow not optimal");
  Solution out;
  out.flow.reserve(arcs.size());
  for (const auto& a : arcs) out.flow.push_back(simplex.flow(a));
  out.potential.reserve(nodes.size());
  for (const auto& n : nodes) out.potential.push_back(simplex.potential(n));
  return out;
}
#pragma GCC diagnostic pop

class FlowSolver {
 public:
  FlowSolver(const Prepared& p, const std::vector<int>* role_filter, const Score* below)
      : p_(p), filter_(role_filter), below_(below) {}

  Result<std::vector<Pick>> run() {
    std::vector<Pick> picks = p_.fixed_picks();
    init_room();
    build_groups();
    if (groups_.empty()) return picks;
    mark_keepable();
    if (auto built = build_stage1(); !built) return std::unexpected(built.error());

    auto stage1 = solve_network(*net_);
    if (!stage1) return std::unexpected(stage1.error());
    flow_ = stage1->flow;
    if (below_ != nullptr) {
      Score oaf = 0;
      for (const Pick& pk : picks) oaf += pk.potential;  // the fixed goals
      for (std::size_t i = 0; i < arcs_.size(); ++i) {
        const ArcInfo& e = arcs_[i];
        if (e.kind == ArcKind::kKeep || e.kind == ArcKind::kFree) oaf += flow_[i] * e.p;
      }
      if (oaf < *below_) return std::vector<Pick>{};
    }
    if (p_.least_workload()) {
      if (auto balanced = balance(stage1->potential); !balanced) return std::unexpected(balanced.error());
    }
    materialize(picks);
    return picks;
  }

 private:
  [[nodiscard]] bool role_ok(int a, int r) const {
    if (filter_ == nullptr) return true;
    return role_allowed((*filter_)[static_cast<std::size_t>(a)], r);
  }

  // The best potential of agent a for goal g (ties: the smallest role id), under the filter.
  Best best(int a, int g) {
    if (p_.class_only()) {
      const auto idx = static_cast<std::size_t>(a) * static_cast<std::size_t>(p_.class_count()) +
                       static_cast<std::size_t>(p_.goal_class(g));
      if (best_known_[idx] == 0) {
        best_cache_[idx] = compute_best(a, g);
        best_known_[idx] = 1;
      }
      return best_cache_[idx];
    }
    return compute_best(a, g);
  }
  Best compute_best(int a, int g) const {
    Best b;
    for (const int r : p_.class_roles(p_.goal_class(g))) {
      if (!role_ok(a, r)) continue;
      const Score s = p_.potential(a, r, g);
      if (s > b.p) b = Best{s, r};
    }
    return b;
  }

  void init_room() {
    const int agents = p_.agent_count();
    room_.resize(static_cast<std::size_t>(agents));
    for (int a = 0; a < agents; ++a) {
      const bool none = filter_ != nullptr && (*filter_)[static_cast<std::size_t>(a)] == kNoRole;
      room_[static_cast<std::size_t>(a)] = none ? 0 : std::max(0, p_.capacity() - p_.fixed_load(a));
    }
    if (p_.class_only()) {
      const auto n = static_cast<std::size_t>(agents) * static_cast<std::size_t>(p_.class_count());
      best_cache_.assign(n, Best{});
      best_known_.assign(n, 0);
    }
  }

  void build_groups() {
    std::unordered_map<std::int64_t, int> by_key;
    const std::int64_t pin_span = p_.agent_count() + 1;
    group_of_.assign(static_cast<std::size_t>(p_.goal_count()), kNone);
    for (int g = 0; g < p_.goal_count(); ++g) {
      if (p_.fixed(g) || p_.goal_pin(g) == kPinnedAway) continue;
      int gi = 0;
      if (p_.class_only()) {
        const std::int64_t key = std::int64_t{p_.goal_class(g)} * pin_span + (p_.goal_pin(g) + 1);
        const auto [it, inserted] = by_key.emplace(key, static_cast<int>(groups_.size()));
        if (inserted) groups_.push_back(Group{.goals = {}, .pin = p_.goal_pin(g)});
        gi = it->second;
      } else {
        gi = static_cast<int>(groups_.size());
        groups_.push_back(Group{.goals = {}, .pin = p_.goal_pin(g)});
      }
      groups_[static_cast<std::size_t>(gi)].goals.push_back(g);
      group_of_[static_cast<std::size_t>(g)] = gi;
    }
  }

  // A goal is keepable when its valid current assignment is one the flow can reproduce: the
  // agent has room, may use the role, and the role is one of its best for the goal.
  void mark_keepable() {
    keepable_.assign(static_cast<std::size_t>(p_.goal_count()), 0);
    for (int g = 0; g < p_.goal_count(); ++g) {
      const int a = p_.cur_agent(g);
      if (group_of_[static_cast<std::size_t>(g)] == kNone || a == kNone) continue;
      const int r = p_.cur_role(g);
      if (room_[static_cast<std::size_t>(a)] == 0 || !role_ok(a, r)) continue;
      if (p_.potential(a, r, g) == best(a, g).p) {
        keepable_[static_cast<std::size_t>(g)] = 1;
        if (p_.stability()) keep_pairs_.emplace_back(group_of_[static_cast<std::size_t>(g)], a);
      }
    }
    std::sort(keep_pairs_.begin(), keep_pairs_.end());
  }

  Result<void> build_stage1() {
    const int agents = p_.agent_count();
    const int ngroups = static_cast<int>(groups_.size());
    sink_ = ngroups + agents;
    const std::int64_t keep_total = static_cast<std::int64_t>(keep_pairs_.size());
    const std::int64_t scale = p_.stability() ? keep_total + 1 : 1;
    // NetworkSimplex sums costs along tree paths: keep (nodes x max cost) far from overflow.
    const std::int64_t node_count = sink_ + 1;
    if (scale > std::numeric_limits<std::int64_t>::max() / 8 / (kScoreOne + 1) / node_count) {
      return fail(ErrorCode::kTooLarge, "reorganize: {} goals and {} agents overflow the flow costs",
                  p_.goal_count(), agents);
    }
    std::size_t worst = groups_.size() + static_cast<std::size_t>(agents) + keep_pairs_.size();
    for (const Group& gr : groups_) worst += gr.pin == kNone ? static_cast<std::size_t>(agents) : 1;
    if (worst > kMaxArcs) {
      return fail(ErrorCode::kTooLarge, "reorganize: {} goal groups x {} agents exceed {} arcs",
                  groups_.size(), agents, kMaxArcs);
    }

    // Candidates: (agent, best) per group, agents in index order.
    std::vector<std::vector<std::pair<int, Best>>> candidates(groups_.size());
    std::vector<Score> top(groups_.size(), 0);
    for (int gi = 0; gi < ngroups; ++gi) {
      const Group& gr = groups_[static_cast<std::size_t>(gi)];
      const int first = gr.pin == kNone ? 0 : gr.pin;
      const int last = gr.pin == kNone ? agents : gr.pin + 1;
      auto& cand = candidates[static_cast<std::size_t>(gi)];
      for (int a = first; a < last; ++a) {
        if (room_[static_cast<std::size_t>(a)] == 0) continue;
        const Best b = best(a, gr.goals.front());
        if (b.p <= 0) continue;
        cand.emplace_back(a, b);
        top[static_cast<std::size_t>(gi)] = std::max(top[static_cast<std::size_t>(gi)], b.p);
      }
    }
    // When no capacity can bind (every agent has room for all goals it is a top agent for;
    // always so without k), every optimum gives each goal one of its top agents, so arcs to the
    // others can never carry flow in stage 1 or on its optimal face: leave them out.
    std::vector<std::int64_t> demand(static_cast<std::size_t>(agents), 0);
    for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
      for (const auto& [a, b] : candidates[gi]) {
        if (b.p == top[gi])
          demand[static_cast<std::size_t>(a)] += static_cast<std::int64_t>(groups_[gi].goals.size());
      }
    }
    bool top_only = true;
    for (int a = 0; a < agents && top_only; ++a) {
      top_only = demand[static_cast<std::size_t>(a)] <= room_[static_cast<std::size_t>(a)];
    }
    std::size_t arc_count = groups_.size() + static_cast<std::size_t>(agents) + keep_pairs_.size();
    for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
      for (const auto& [a, b] : candidates[gi]) arc_count += !top_only || b.p == top[gi] ? 1U : 0U;
    }
    net_ = std::make_unique<Network>(sink_ + 1, arc_count);
    arcs_.reserve(arc_count);
    has_arc_.assign(static_cast<std::size_t>(agents), 0);
    group_arcs_.assign(groups_.size(), {});

    std::size_t kp = 0;  // cursor into keep_pairs_
    std::int64_t total = 0;
    for (int gi = 0; gi < ngroups; ++gi) {
      const auto size = static_cast<std::int64_t>(groups_[static_cast<std::size_t>(gi)].goals.size());
      total += size;
      net_->supply[static_cast<std::size_t>(gi)] = size;
      for (const auto& [a, b] : candidates[static_cast<std::size_t>(gi)]) {
        std::int64_t keep = 0;
        while (kp < keep_pairs_.size() && keep_pairs_[kp] < std::pair{gi, a}) ++kp;
        while (kp < keep_pairs_.size() && keep_pairs_[kp] == std::pair{gi, a}) ++keep, ++kp;
        if (top_only && b.p < top[static_cast<std::size_t>(gi)]) continue;
        has_arc_[static_cast<std::size_t>(a)] = 1;
        const std::int64_t free_cost = -b.p * scale;
        if (keep > 0) add(ArcInfo{ArcKind::kKeep, gi, a, keep, free_cost - 1, b.p, b.role}, gi, ngroups + a);
        add(ArcInfo{ArcKind::kFree, gi, a, size, free_cost, b.p, b.role}, gi, ngroups + a);
      }
      add(ArcInfo{ArcKind::kBypass, gi, kNone, size, 0, 0, kNone}, gi, sink_);
    }
    net_->supply[static_cast<std::size_t>(sink_)] = -total;
    sink_arc_.assign(static_cast<std::size_t>(agents), kNone);
    for (int a = 0; a < agents; ++a) {
      if (has_arc_[static_cast<std::size_t>(a)] == 0) continue;
      sink_arc_[static_cast<std::size_t>(a)] =
          add(ArcInfo{ArcKind::kSink, kNone, a, room_[static_cast<std::size_t>(a)], 0, 0, kNone}, ngroups + a,
              sink_);
    }
    return {};
  }

  int add(const ArcInfo& info, int from, int to) {
    const int id = net_->add_arc(from, to, info.cap, info.cost);
    CADRE_EXPECTS(id == static_cast<int>(arcs_.size()));
    arcs_.push_back(info);
    if (info.kind == ArcKind::kKeep || info.kind == ArcKind::kFree) {
      group_arcs_[static_cast<std::size_t>(info.group)].push_back(id);
    }
    return id;
  }

  [[nodiscard]] int node_of_source(const ArcInfo& e) const {
    return e.kind == ArcKind::kSink ? static_cast<int>(groups_.size()) + e.agent : e.group;
  }
  [[nodiscard]] int node_of_target(const ArcInfo& e) const {
    return e.kind == ArcKind::kKeep || e.kind == ArcKind::kFree ? static_cast<int>(groups_.size()) + e.agent
                                                                : sink_;
  }

  // Stage 2: minimum sum(load^2) on the optimal face of stage 1 (see the file comment).
  Result<void> balance(const std::vector<std::int64_t>& pi) {
    const std::size_t m = arcs_.size();
    std::vector<std::int64_t> reduced(m);
    for (std::size_t i = 0; i < m; ++i) {
      const ArcInfo& e = arcs_[i];
      // LEMON: reduced cost = cost + pi(source) - pi(target); checked, not assumed.
      reduced[i] = e.cost + pi[static_cast<std::size_t>(node_of_source(e))] -
                   pi[static_cast<std::size_t>(node_of_target(e))];
      if ((reduced[i] > 0 && flow_[i] != 0) || (reduced[i] < 0 && flow_[i] != e.cap)) {
        return fail(ErrorCode::kInternal, "reorganize: stage-1 duals fail complementary slackness");
      }
    }
    // An agent's load can vary on the face only if its sink arc is free (reduced cost 0) and a
    // free group arc enters it; the most it can take is its fixed inflow plus those arcs.
    const int agents = p_.agent_count();
    std::vector<std::int64_t> most(static_cast<std::size_t>(agents), 0);
    std::vector<char> varies(static_cast<std::size_t>(agents), 0);
    for (std::size_t i = 0; i < m; ++i) {
      const ArcInfo& e = arcs_[i];
      if (e.kind != ArcKind::kKeep && e.kind != ArcKind::kFree) continue;
      most[static_cast<std::size_t>(e.agent)] += reduced[i] == 0 ? e.cap : flow_[i];
      if (reduced[i] == 0) varies[static_cast<std::size_t>(e.agent)] = 1;
    }
    std::vector<char> flexible(static_cast<std::size_t>(agents), 0);
    std::int64_t level_max = 0;
    std::int64_t total = 0;
    int flex_count = 0;
    for (int a = 0; a < agents; ++a) {
      const int s = sink_arc_[static_cast<std::size_t>(a)];
      const std::int64_t load = p_.fixed_load(a) + (s == kNone ? 0 : flow_[static_cast<std::size_t>(s)]);
      level_max = std::max(level_max, load);
      if (s == kNone || reduced[static_cast<std::size_t>(s)] != 0 ||
          varies[static_cast<std::size_t>(a)] == 0) {
        continue;
      }
      flexible[static_cast<std::size_t>(a)] = 1;
      auto& up = most[static_cast<std::size_t>(a)];
      up = std::min(up, arcs_[static_cast<std::size_t>(s)].cap);
      total += load;
      ++flex_count;
    }
    if (flex_count == 0) return {};  // every load is fixed on the face

    std::int64_t level = std::min(level_max, total / flex_count + 2);
    for (;;) {
      const bool exact = level >= level_max;
      std::int64_t hint = static_cast<std::int64_t>(m);
      for (int a = 0; a < agents; ++a) {
        if (flexible[static_cast<std::size_t>(a)] != 0)
          hint += std::min(most[static_cast<std::size_t>(a)], level) + 1;
      }
      Network net2(sink_ + 1, static_cast<std::size_t>(hint));
      std::vector<int> mapped(m, kNone);
      std::vector<std::vector<int>> units(static_cast<std::size_t>(agents));
      for (std::size_t i = 0; i < m; ++i) {
        const ArcInfo& e = arcs_[i];
        const int from = node_of_source(e);
        const int to = node_of_target(e);
        if (e.kind == ArcKind::kSink && flexible[static_cast<std::size_t>(e.agent)] != 0) {
          const std::int64_t base = p_.fixed_load(e.agent);
          const std::int64_t up = most[static_cast<std::size_t>(e.agent)];
          const std::int64_t n_units = std::clamp<std::int64_t>(level - base, 0, up);
          auto& list = units[static_cast<std::size_t>(e.agent)];
          for (std::int64_t u = 1; u <= n_units; ++u) {
            list.push_back(net2.add_arc(from, to, 1, 2 * (base + u) - 1));
          }
          if (!exact && up > n_units) list.push_back(net2.add_arc(from, to, up - n_units, 2 * level + 1));
          continue;
        }
        if (reduced[i] == 0 && e.kind != ArcKind::kSink) {
          mapped[i] = net2.add_arc(from, to, e.cap, 0);
          continue;
        }
        // Fixed on the face: move its flow into the supplies.
        net2.supply[static_cast<std::size_t>(from)] -= flow_[i];
        net2.supply[static_cast<std::size_t>(to)] += flow_[i];
      }
      for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
        net2.supply[gi] += static_cast<std::int64_t>(groups_[gi].goals.size());
      }
      net2.supply[static_cast<std::size_t>(sink_)] += net_->supply[static_cast<std::size_t>(sink_)];

      auto stage2 = solve_network(net2);
      if (!stage2) return std::unexpected(stage2.error());

      bool tight = true;
      if (!exact) {
        for (int a = 0; a < agents && tight; ++a) {
          if (flexible[static_cast<std::size_t>(a)] == 0) continue;
          std::int64_t load = p_.fixed_load(a);
          for (const int id : units[static_cast<std::size_t>(a)])
            load += stage2->flow[static_cast<std::size_t>(id)];
          tight = load <= level + 1;
        }
      }
      if (!tight) {
        level = std::min(level_max, std::max<std::int64_t>(2 * level, level + 1));
        continue;
      }
      for (std::size_t i = 0; i < m; ++i) {
        if (mapped[i] != kNone) flow_[i] = stage2->flow[static_cast<std::size_t>(mapped[i])];
      }
      return {};
    }
  }

  // Turns group -> agent flows into picks: an agent first gets back the goals it already has
  // (in id order), then the group's other goals go in id order to agents in index order.
  void materialize(std::vector<Pick>& picks) {
    std::vector<std::int64_t> want(static_cast<std::size_t>(p_.agent_count()), 0);
    arc_of_agent_.assign(static_cast<std::size_t>(p_.agent_count()), kNone);
    std::vector<char> taken;
    for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
      const Group& gr = groups_[gi];
      std::vector<int> touched;  // agents with flow, ascending (arcs were added in agent order)
      for (const int id : group_arcs_[gi]) {
        const std::int64_t f = flow_[static_cast<std::size_t>(id)];
        if (f <= 0) continue;
        const int a = arcs_[static_cast<std::size_t>(id)].agent;
        if (want[static_cast<std::size_t>(a)] == 0) touched.push_back(a);
        want[static_cast<std::size_t>(a)] += f;
        arc_of_agent_[static_cast<std::size_t>(a)] = id;
      }
      taken.assign(gr.goals.size(), 0);
      for (std::size_t i = 0; i < gr.goals.size(); ++i) {
        const int g = gr.goals[i];
        const int a = p_.cur_agent(g);
        if (keepable_[static_cast<std::size_t>(g)] == 0 || want[static_cast<std::size_t>(a)] == 0) continue;
        place(picks, g, a);
        --want[static_cast<std::size_t>(a)];
        taken[i] = 1;
      }
      std::size_t t = 0;
      for (std::size_t i = 0; i < gr.goals.size(); ++i) {
        if (taken[i] != 0) continue;
        while (t < touched.size() && want[static_cast<std::size_t>(touched[t])] == 0) ++t;
        if (t == touched.size()) break;  // the rest stays unassigned
        const int a = touched[t];
        place(picks, gr.goals[i], a);
        --want[static_cast<std::size_t>(a)];
      }
      for (const int a : touched) want[static_cast<std::size_t>(a)] = 0;
    }
  }

  void place(std::vector<Pick>& picks, int g, int a) {
    const ArcInfo& e = arcs_[static_cast<std::size_t>(arc_of_agent_[static_cast<std::size_t>(a)])];
    Pick& pk = picks[static_cast<std::size_t>(g)];
    pk.agent = a;
    pk.potential = e.p;
    // Among the agent's best roles keep the current one, else the smallest id.
    const int r = p_.cur_role(g);
    pk.role = p_.cur_agent(g) == a && role_ok(a, r) && p_.potential(a, r, g) == e.p ? r : e.role;
  }

  const Prepared& p_;
  const std::vector<int>* filter_;
  const Score* below_;
  std::vector<int> room_;
  std::vector<Best> best_cache_;
  std::vector<char> best_known_;
  std::vector<Group> groups_;
  std::vector<int> group_of_;
  std::vector<char> keepable_;
  std::vector<std::pair<int, int>> keep_pairs_;  // (group, agent), one per keepable goal
  std::unique_ptr<Network> net_;
  std::vector<ArcInfo> arcs_;
  std::vector<std::vector<int>> group_arcs_;
  std::vector<char> has_arc_;
  std::vector<int> sink_arc_;
  std::vector<std::int64_t> flow_;
  std::vector<int> arc_of_agent_;  // materialize: agent -> one of its arcs from the current group
  int sink_ = 0;
};

}  // namespace

Result<std::vector<Pick>> solve_flow(const Prepared& p, const std::vector<int>* role_filter, const Score* below) {
  FlowSolver solver(p, role_filter, below);
  return solver.run();
}

}  // namespace cadre::reorg::detail
