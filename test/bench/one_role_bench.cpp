// one_role_bench: one-role-per-agent reorganization on random organizations, side by side:
// cadre's branch and bound (the replicated path), GLPK (the former path, OneRoleMethod::kGlpk)
// and HiGHS (scipy.optimize.milp, test/bench/one_role_highs.py, run by this harness on the same
// instances written to a file). Not a pass/fail test; it prints percentiles.
//
//   build/test/bench/one_role_bench [--small N] [--large N] [--glpk N] [--seed S]
//       [--work-limit W] [--glpk-nodes W] [--dir DIR] [--python /usr/bin/python3]
//       [--highs test/bench/one_role_highs.py]
//
// The family (issue 14): 4-8 roles, each requiring 2-4 of 8 capabilities (so requirements
// overlap), each achieving 1-3 of 2-5 goal classes (0.5..1.0), rcf kinds mixed (mean, minimum,
// geometric, weighted); 3-6 agent types with possesses in {0, 0.3, 0.4, .., 1.0}, 40 % of the
// agents with 1-2 capabilities overridden from the same set; one role per agent, at most 2 goals
// per agent, stability and least_workload on; a first assignment (kFull, nothing current) at
// 14 agents x 30 goals and 30 x 100; and, for the branch and bound, the full reorganization after
// the first answer's first agent is lost (lost-full), and the partial one (lost-part). Times are of the solver call only.
// Single-threaded; deterministic for a seed.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cadre/reorg/reorganizer.hpp"

namespace {

using namespace cadre::reorg;

struct Options {
  int small = 500;
  int large = 200;
  int glpk = 40;  // GLPK runs on the first N instances of each size (it is slow)
  std::uint64_t seed = 1;
  std::int64_t work_limit = kDefaultOneRoleWorkLimit;
  std::int64_t glpk_nodes = kDefaultOneRoleWorkLimit;
  std::string dir = "/tmp/one_role_bench";
  std::string python = "/usr/bin/python3";
  std::string highs = std::string(CADRE_SOURCE_DIR) + "/test/bench/one_role_highs.py";
};

struct Instance {
  Organization org;
  ReorgProblem problem;
  int classes = 0;
};

constexpr int kCaps = 8;

class Gen {
 public:
  explicit Gen(std::uint64_t seed) : rng_(seed) {}
  int uniform(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool coin(double p) { return std::bernoulli_distribution(p)(rng_); }
  double possess() {  // {0, 0.3, 0.4, ..., 1.0}
    const int i = uniform(0, 8);
    return i == 0 ? 0.0 : 0.2 + 0.1 * i;
  }

  void build(Instance& in, int agents, int goals) {
    Organization& org = in.org;
    org.name = "one_role_bench";
    for (int c = 0; c < kCaps; ++c) org.capabilities.push_back({CapabilityId{fmt::format("c{}", c)}, "", {}});
    const int roles = uniform(4, 8);
    in.classes = uniform(2, 5);
    for (int r = 0; r < roles; ++r) {
      Role role;
      role.id = RoleId{fmt::format("r{}", r)};
      std::vector<int> caps(kCaps);
      for (int c = 0; c < kCaps; ++c) caps[static_cast<std::size_t>(c)] = c;
      std::shuffle(caps.begin(), caps.end(), rng_);
      const int n = uniform(2, 4);
      for (int i = 0; i < n; ++i) {
        const CapabilityId cap{fmt::format("c{}", caps[static_cast<std::size_t>(i)])};
        role.requires_caps.push_back(cap);
        role.weights[cap] = uniform(1, 3);
      }
      const int achieves = uniform(1, 3);
      for (int i = 0; i < achieves; ++i) {
        role.achieves[GoalClassId{fmt::format("g{}", uniform(0, in.classes - 1))}] = 0.5 + 0.1 * uniform(0, 5);
      }
      role.achieves[GoalClassId{fmt::format("g{}", r % in.classes)}] = 0.5 + 0.1 * uniform(0, 5);
      role.rcf = static_cast<RcfKind>(uniform(0, 3));
      org.roles.push_back(std::move(role));
    }
    const int types = uniform(3, 6);
    for (int t = 0; t < types; ++t) {
      AgentType type;
      type.id = AgentTypeId{fmt::format("t{}", t)};
      for (int c = 0; c < kCaps; ++c) type.possesses[CapabilityId{fmt::format("c{}", c)}] = possess();
      org.agent_types.push_back(std::move(type));
    }
    auto& ap = org.policies.assignment;
    ap.one_role_per_agent = true;
    ap.max_goals_per_agent = 2;
    org.policies.reorganization.stability = true;
    org.policies.reorganization.least_workload = true;
    ReorgProblem& p = in.problem;
    for (int a = 0; a < agents; ++a) {
      Agent agent;
      agent.id = AgentId{fmt::format("a{:02}", a)};
      const AgentType& type = org.agent_types[static_cast<std::size_t>(uniform(0, types - 1))];
      agent.types.push_back(type.id);
      agent.possesses = type.possesses;
      if (coin(0.4)) {
        const int n = uniform(1, 2);
        for (int i = 0; i < n; ++i) agent.possesses[CapabilityId{fmt::format("c{}", uniform(0, kCaps - 1))}] = possess();
      }
      p.agents.push_back(std::move(agent));
    }
    for (int g = 0; g < goals; ++g) {
      p.goals.push_back(GoalToAssign{.id = GoalId{static_cast<std::uint64_t>(g + 1)},
                                     .cls = GoalClassId{fmt::format("g{}", uniform(0, in.classes - 1))},
                                     .params = {}});
    }
    p.mode = ReorgMode::kFull;
  }

 private:
  std::mt19937_64 rng_;
};

nlohmann::json to_json(const Instance& in, int id) {
  const Organization& org = in.org;
  const ReorgProblem& p = in.problem;
  std::vector<int> count(static_cast<std::size_t>(in.classes), 0);
  for (const auto& g : p.goals) ++count[static_cast<std::size_t>(std::stoi(g.cls.value().substr(1)))];
  nlohmann::json pot = nlohmann::json::array();
  for (const Agent& a : p.agents) {
    nlohmann::json by_role = nlohmann::json::array();
    for (const Role& r : org.roles) {
      nlohmann::json by_class = nlohmann::json::array();
      for (int c = 0; c < in.classes; ++c) by_class.push_back(org.potential(a, r, GoalClassId{fmt::format("g{}", c)}));
      by_role.push_back(std::move(by_class));
    }
    pot.push_back(std::move(by_role));
  }
  return {{"id", id},
          {"agents", p.agents.size()},
          {"roles", org.roles.size()},
          {"classes", in.classes},
          {"k", *org.policies.assignment.max_goals_per_agent},
          {"count", count},
          {"p", pot}};
}

struct Run {
  bool ok = false;
  double ms = 0;
  Score oaf = 0;
  std::int64_t workload = 0;
  Score gap = 0;
  std::int64_t work = 0;
  std::string error;
};

Run run(ReorgProblem problem, OneRoleMethod method, std::int64_t limit) {
  problem.one_role_method = method;
  problem.work_limit = limit;
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = reorganize(problem);
  const auto t1 = std::chrono::steady_clock::now();
  Run out;
  out.ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  if (!r) {
    out.error = r.error().message;
    return out;
  }
  out.ok = true;
  out.oaf = r->oaf;
  out.workload = r->workload;
  out.gap = r->gap;
  out.work = r->work;
  return out;
}

// The reorganization after a loss: the first answer becomes the current assignment set, its
// first agent is lost, and the rest is reorganized in `mode` (kFull: stability keeps what it can,
// the current roles warm-start the search; kPartial, cadre's default on_change: only the lost
// agent's goals are placed again).
Run run_after_loss(const ReorgProblem& problem, std::int64_t limit, ReorgMode mode) {
  const auto first = reorganize(problem);
  if (!first || first->assignments.empty()) return Run{};
  ReorgProblem next = problem;
  next.current = first->assignments;
  const AgentId lost = first->assignments.front().agent;
  std::erase_if(next.agents, [&](const Agent& a) { return a.id == lost; });
  next.mode = mode;
  return run(std::move(next), OneRoleMethod::kBranchAndBound, limit);
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())) - 1.0);
  return v[std::min(i, v.size() - 1)];
}

void print_row(const std::string& size, const std::string& solver, const std::vector<double>& ms, int n, int zero_gap,
               const std::string& extra) {
  fmt::print("{:<9} {:<8} {:>5} {:>9.3f} {:>9.3f} {:>9.3f} {:>10.3f} {:>8}  {}\n", size, solver, n,
             percentile(ms, 0.5), percentile(ms, 0.9), percentile(ms, 0.99),
             ms.empty() ? 0.0 : *std::max_element(ms.begin(), ms.end()), fmt::format("{}/{}", zero_gap, n), extra);
}

int bench_size(const Options& o, int agents, int goals, int count) {
  const std::string size = fmt::format("{}x{}", agents, goals);
  const std::string in_path = fmt::format("{}/{}.jsonl", o.dir, size);
  const std::string out_path = fmt::format("{}/{}.highs.jsonl", o.dir, size);
  std::ofstream file(in_path);
  if (!file) {
    fmt::print(stderr, "one_role_bench: cannot write {}\n", in_path);
    return 2;
  }
  std::vector<Run> bnb;
  std::vector<Run> glpk;
  std::vector<Run> warm;
  std::vector<Run> partial;
  for (int i = 0; i < count; ++i) {
    const std::uint64_t seed = o.seed * std::uint64_t{1'000'003} + static_cast<std::uint64_t>(agents) * 1000U +
                               static_cast<std::uint64_t>(i);
    Gen gen(seed);
    Instance in;
    gen.build(in, agents, goals);
    in.problem.org = &in.org;
    bnb.push_back(run(in.problem, OneRoleMethod::kBranchAndBound, o.work_limit));
    warm.push_back(run_after_loss(in.problem, o.work_limit, ReorgMode::kFull));
    partial.push_back(run_after_loss(in.problem, o.work_limit, ReorgMode::kPartial));
    if (i < o.glpk) glpk.push_back(run(in.problem, OneRoleMethod::kGlpk, o.glpk_nodes));
    file << to_json(in, i).dump() << '\n';
  }
  file.close();
  std::remove(out_path.c_str());
  const std::string cmd = fmt::format("'{}' '{}' '{}' '{}'", o.python, o.highs, in_path, out_path);
  const int rc = std::system(cmd.c_str());
  std::map<int, nlohmann::json> highs;
  if (rc != 0) {
    fmt::print(stderr, "one_role_bench: the HiGHS peer failed ({}): {}\n", rc, cmd);
  } else {
    std::ifstream res(out_path);
    std::string line;
    while (std::getline(res, line)) {
      if (line.empty()) continue;
      auto j = nlohmann::json::parse(line);
      const int id = j.at("id").get<int>();
      if (id >= 0 && id < count) highs[id] = j;
    }
  }

  // bnb
  std::vector<double> ms;
  int zero = 0;
  int failed = 0;
  std::vector<double> work;
  Score worst_gap = 0;
  for (const Run& r : bnb) {
    if (!r.ok) {
      ++failed;
      continue;
    }
    ms.push_back(r.ms);
    work.push_back(static_cast<double>(r.work));
    zero += r.gap == 0 ? 1 : 0;
    worst_gap = std::max(worst_gap, r.gap);
  }
  std::string hardest;  // the instances that reached the work limit
  for (std::size_t i = 0; i < bnb.size(); ++i) {
    if (bnb[i].ok && bnb[i].work >= o.work_limit) hardest += fmt::format(" {}", i);
  }
  if (!hardest.empty()) fmt::print("{}: bnb reached its work limit on instances{} (ids in {})\n", size, hardest, in_path);
  print_row(size, "bnb", ms, count, zero,
            fmt::format("work p50 {:.0f} p99 {:.0f} max {:.0f}; largest gap {}; failed {}", percentile(work, 0.5),
                        percentile(work, 0.99), work.empty() ? 0.0 : *std::max_element(work.begin(), work.end()),
                        format_score(worst_gap), failed));
  // bnb after a loss, full and partial
  for (const auto* runs : {&warm, &partial}) {
    ms.clear();
    work.clear();
    zero = 0;
    int n = 0;
    for (const Run& r : *runs) {
      if (!r.ok) continue;
      ++n;
      ms.push_back(r.ms);
      work.push_back(static_cast<double>(r.work));
      zero += r.gap == 0 ? 1 : 0;
    }
    const bool full = runs == &warm;
    print_row(size, full ? "lost-full" : "lost-part", ms, n, zero,
              fmt::format("{} after one agent lost; work p50 {:.0f} p99 {:.0f} max {:.0f}", full ? "full, warm" : "partial",
                          percentile(work, 0.5), percentile(work, 0.99),
                          work.empty() ? 0.0 : *std::max_element(work.begin(), work.end())));
  }
  // glpk
  ms.clear();
  int glpk_done = 0;
  int glpk_agree = 0;
  for (std::size_t i = 0; i < glpk.size(); ++i) {
    const Run& r = glpk[i];
    ms.push_back(r.ms);  // a run stopped at the node limit counts with its time
    if (!r.ok) continue;
    ++glpk_done;
    glpk_agree += r.oaf == bnb[i].oaf && r.workload == bnb[i].workload ? 1 : 0;
  }
  print_row(size, "glpk", ms, static_cast<int>(glpk.size()), glpk_done,
            fmt::format("finished within {} nodes: {}; oaf and workload equal to bnb's: {}", o.glpk_nodes, glpk_done,
                        glpk_agree));
  // highs
  ms.clear();
  int highs_opt = 0;
  int agree = 0;
  int bnb_better = 0;
  int highs_better = 0;
  for (const auto& [id, j] : highs) {
    ms.push_back(j.at("ms").get<double>());
    if (j.at("status").get<int>() != 0) continue;
    ++highs_opt;
    const Run& b = bnb[static_cast<std::size_t>(id)];
    const auto oaf = j.at("oaf").get<Score>();
    const auto wl = j.at("workload").get<std::int64_t>();
    if (b.oaf == oaf && b.workload == wl) {
      ++agree;
    } else if (b.oaf > oaf || (b.oaf == oaf && b.workload < wl)) {
      ++bnb_better;
    } else {
      ++highs_better;
    }
  }
  print_row(size, "highs", ms, static_cast<int>(highs.size()), highs_opt,
            fmt::format("optimal: {}; (oaf, workload) equal to bnb's: {}, bnb better: {}, highs better: {}", highs_opt,
                        agree, bnb_better, highs_better));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const std::string v = argv[i + 1];
    if (k == "--small") o.small = std::stoi(v);
    else if (k == "--large") o.large = std::stoi(v);
    else if (k == "--glpk") o.glpk = std::stoi(v);
    else if (k == "--seed") o.seed = std::stoull(v);
    else if (k == "--work-limit") o.work_limit = std::stoll(v);
    else if (k == "--glpk-nodes") o.glpk_nodes = std::stoll(v);
    else if (k == "--dir") o.dir = v;
    else if (k == "--python") o.python = v;
    else if (k == "--highs") o.highs = v;
    else {
      fmt::print(stderr, "one_role_bench: unknown flag {} (see the file comment)\n", k);
      return 2;
    }
  }
  if (std::system(fmt::format("mkdir -p '{}'", o.dir).c_str()) != 0) return 2;
  fmt::print("one-role reorganization, first assignment (kFull), k = 2; times in ms of the solver call\n");
  fmt::print("bnb work limit {} flow solves; GLPK node limit {}; HiGHS mip_rel_gap 0\n", o.work_limit, o.glpk_nodes);
  fmt::print("{:<9} {:<8} {:>5} {:>9} {:>9} {:>9} {:>10} {:>8}\n", "size", "solver", "n", "p50", "p90", "p99", "max",
             "gap 0");
  if (int rc = bench_size(o, 14, 30, o.small); rc != 0) return rc;
  return bench_size(o, 30, 100, o.large);
}
