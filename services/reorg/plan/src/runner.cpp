#include "cadre/reorg/plan/runner.hpp"

#include <algorithm>

#include <nlohmann/json.hpp>

namespace cadre::reorg::plan {

namespace {
std::string where(const SourceLocation& w) {
  return w.line > 0 ? fmt::format("{}:{}:{}", w.file, w.line, w.column) : w.file;
}
}  // namespace

Result<GoalId> resolve(const config::GoalRef& ref, const GoalTree& tree) {
  if (ref.id) {
    const GoalInstance* g = tree.find(*ref.id);
    if (g == nullptr) return fail(ErrorCode::kNotFound, "no goal {}", *ref.id);
    return *ref.id;
  }
  if (!ref.cls) return fail(ErrorCode::kInvalidInput, "a goal reference needs an id or a class");
  std::vector<GoalId> found;
  for (const auto& [id, g] : tree.instances()) {
    if (g.cls == *ref.cls && !is_final(g.state) && matches_common(ref.match, g.params) &&
        std::all_of(ref.match.begin(), ref.match.end(), [&](const auto& kv) { return g.params.contains(kv.first); })) {
      found.push_back(id);
    }
  }
  const std::string what = ref.match.empty() ? ref.cls->value() : fmt::format("{}({})", *ref.cls, to_string(ref.match));
  if (found.empty()) return fail(ErrorCode::kNotFound, "no live {} goal", what);
  if (found.size() > 1) {
    return fail(ErrorCode::kInvalidInput, "{} live {} goals match; name one by id or by its parameters", found.size(), what);
  }
  return found.front();
}

Result<Input> to_input(const config::ScenarioStep& s, const GoalTree& tree) {
  using Kind = config::ScenarioStep::Kind;
  auto goal = [&]() { return resolve(s.goal, tree); };
  switch (s.kind) {
    case Kind::kEvent: {
      auto g = goal();
      if (!g) return std::unexpected(g.error());
      return Input{AppEvent{s.event, s.params, *g}};
    }
    case Kind::kAchieved: {
      auto g = goal();
      if (!g) return std::unexpected(g.error());
      return Input{GoalAchieved{*g}};
    }
    case Kind::kFailed: {
      auto g = goal();
      if (!g) return std::unexpected(g.error());
      return Input{GoalFailed{*g}};
    }
    case Kind::kAgentLost: return Input{AgentLost{s.agent}};
    case Kind::kAgentAdded: return Input{AgentJoined{s.new_agent}};
    case Kind::kPossesses: return Input{PossessesChanged{s.agent, s.capability, s.value}};
    case Kind::kCommand: {
      if (s.command == "decommission") return Input{Decommission{s.agent}};
      if (s.command == "readmit") return Input{Readmit{s.agent}};
      if (s.command == "forbid") return Input{ForbidRole{s.role, s.agent}};
      if (s.command == "allow") return Input{AllowRole{s.role, s.agent}};
      if (s.command == "pin" || s.command == "unpin") {
        auto g = goal();
        if (!g) return std::unexpected(g.error());
        if (s.command == "pin") return Input{PinGoal{*g, s.agent}};
        return Input{UnpinGoal{*g}};
      }
      return fail(ErrorCode::kInvalidInput, "unknown command '{}'", s.command);
    }
  }
  return fail(ErrorCode::kInvalidInput, "unknown step kind");
}

ScenarioRunner::ScenarioRunner(Organization org, const config::Team& team) : cc_(std::move(org)) {
  for (const auto& a : team.agents) {
    team_ok_ = cc_.add_agent(a);
    if (!team_ok_) break;
  }
}

StepRecord ScenarioRunner::record(std::string label, std::string event, StepReport report) const {
  StepRecord r;
  r.step = next_step_;
  r.label = std::move(label);
  r.event = std::move(event);
  r.report = std::move(report);
  for (const auto& [id, g] : cc_.goals().instances()) r.goals.push_back(g);
  r.assignments = cc_.assignments();
  r.agents = cc_.agents();
  return r;
}

Result<StepRecord> ScenarioRunner::start() {
  if (!team_ok_) return std::unexpected(team_ok_.error());
  auto rep = cc_.start();
  if (!rep) return std::unexpected(rep.error());
  StepRecord r = record("start", "initial trigger", std::move(*rep));
  ++next_step_;
  return r;
}

Result<StepRecord> ScenarioRunner::step(const config::ScenarioStep& s) {
  auto in = to_input(s, cc_.goals());
  if (!in) {
    return fail(in.error().code, "{}: step {} rejected: {}", where(s.where), next_step_, in.error().message);
  }
  auto rep = cc_.apply(*in);
  if (!rep) {
    return fail(rep.error().code, "{}: step {} rejected: {}", where(s.where), next_step_, rep.error().message);
  }
  StepRecord r = record(s.label, describe(*in), std::move(*rep));
  ++next_step_;
  return r;
}

// --- rendering ---------------------------------------------------------------------------------

nlohmann::json to_json(const Value& v) {
  struct Visitor {
    nlohmann::json operator()(bool b) const { return b; }
    nlohmann::json operator()(std::int64_t i) const { return i; }
    nlohmann::json operator()(double d) const { return d; }
    nlohmann::json operator()(const std::string& s) const { return s; }
    nlohmann::json operator()(const Point& p) const { return nlohmann::json::array({p.x, p.y}); }
    nlohmann::json operator()(const Polygon& poly) const {
      nlohmann::json out = nlohmann::json::array();
      for (const auto& p : poly) out.push_back(nlohmann::json::array({p.x, p.y}));
      return out;
    }
  };
  return std::visit(Visitor{}, v);
}

namespace {
nlohmann::json assignment_json(const Assignment& a) {
  return {{"agent", a.agent.value()}, {"role", a.role.value()}, {"goal", a.goal.value},
          {"potential", to_double(a.potential)}};
}

// Short parameter text for tables: polygons are summarized, not printed point by point.
std::string brief(const Params& params) {
  std::string out;
  for (const auto& [name, value] : params) {
    if (!out.empty()) out += ", ";
    if (const auto* poly = std::get_if<Polygon>(&value)) {
      out += fmt::format("{}=<{} points>", name, poly->size());
    } else {
      out += name + "=" + to_string(value);
    }
  }
  return out;
}
}  // namespace

nlohmann::json render_json(const StepRecord& r) {
  nlohmann::json goals = nlohmann::json::array();
  for (const auto& g : r.goals) {
    nlohmann::json params = nlohmann::json::object();
    for (const auto& [name, v] : g.params) params[name] = to_json(v);
    goals.push_back({{"id", g.id.value},
                     {"class", g.cls.value()},
                     {"params", params},
                     {"state", std::string{to_string(g.state)}},
                     {"parent", g.parent ? nlohmann::json(g.parent->value) : nlohmann::json(nullptr)}});
  }
  nlohmann::json assignments = nlohmann::json::array();
  for (const auto& a : r.assignments) assignments.push_back(assignment_json(a));
  nlohmann::json added = nlohmann::json::array(), withdrawn = nlohmann::json::array();
  for (const auto& a : r.report.added) added.push_back(assignment_json(a));
  for (const auto& a : r.report.withdrawn) withdrawn.push_back(assignment_json(a));
  nlohmann::json updated = nlohmann::json::array();
  for (const auto& a : r.report.updated) updated.push_back(assignment_json(a));
  nlohmann::json unassigned = nlohmann::json::array();
  for (GoalId id : r.report.unassignable) unassigned.push_back(id.value);
  nlohmann::json notices = nlohmann::json::array();
  for (const auto& n : r.report.notices) notices.push_back({{"on", n.on}, {"action", n.action}, {"text", n.text}});
  nlohmann::json agents = nlohmann::json::array();
  for (const auto& [id, rec] : r.agents) {
    agents.push_back({{"id", id.value()}, {"live", rec.live}, {"decommissioned", rec.decommissioned}});
  }
  return {{"step", r.step},       {"label", r.label},
          {"event", r.event},     {"goals", goals},
          {"assignments", assignments}, {"oaf", to_double(r.report.oaf)},
          {"unassigned", unassigned},   {"reorganized", r.report.reorganized},
          {"mode", std::string{to_string(r.report.mode)}}, {"added", added},
          {"withdrawn", withdrawn},     {"updated", updated},
          {"gap", to_double(r.report.gap)}, {"notices", notices},
          {"agents", agents}};
}

std::string render_text(const StepRecord& r) {
  std::string out = fmt::format("=== step {}: {}{}\n", r.step, r.event, r.label.empty() ? "" : "  (" + r.label + ")");
  out += "goal tree:\n";
  std::map<GoalId, const GoalInstance*> by_id;
  for (const auto& g : r.goals) by_id.emplace(g.id, &g);
  std::function<void(const GoalInstance&, int)> walk = [&](const GoalInstance& g, int depth) {
    const std::string name = fmt::format("{:>{}}{}({})", "", depth * 2, g.cls, brief(g.params));
    out += fmt::format("  #{:<4} {:<58} {}\n", g.id.value, name, to_string(g.state));
    for (GoalId c : g.children) {
      if (auto it = by_id.find(c); it != by_id.end()) walk(*it->second, depth + 1);
    }
  };
  for (const auto& g : r.goals) {
    if (!g.parent) walk(g, 0);
  }
  out += fmt::format("assignments ({}):\n", r.assignments.size());
  for (const auto& a : r.assignments) {
    const GoalInstance* g = by_id.contains(a.goal) ? by_id.at(a.goal) : nullptr;
    const std::string goal = g ? fmt::format("{}({})", g->cls, brief(g->params)) : "?";
    out += fmt::format("  <A: {}, R: {}, G: {} #{}>  potential {}\n", a.agent, a.role, goal, a.goal.value,
                       format_score(a.potential));
  }
  out += fmt::format("oaf {}", format_score(r.report.oaf));
  if (r.report.reorganized) {
    out += fmt::format("   ({} reorganization)", to_string(r.report.mode));
  } else {
    out += "   (no reorganization)";
  }
  if (r.report.gap > 0) out += fmt::format("   optimality gap at most {} (work limit reached)", format_score(r.report.gap));
  out += "\n";
  if (!r.report.unassignable.empty()) {
    std::vector<std::string> ids;
    for (GoalId id : r.report.unassignable) ids.push_back(fmt::format("#{}", id.value));
    out += fmt::format("unassigned: {}\n", fmt::join(ids, " "));
  }
  for (const auto& n : r.report.notices) out += fmt::format("{}: {}\n", n.action, n.text);
  return out;
}

}  // namespace cadre::reorg::plan
