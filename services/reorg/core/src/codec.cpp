#include "cadre/reorg/codec.hpp"

#include <cmath>

namespace cadre::reorg {

using nlohmann::json;

namespace {
template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};

// --- small decoding helpers: every failure names the key -----------------------------------
Result<const json*> member(const json& j, const char* key) {
  if (!j.is_object()) return fail(ErrorCode::kInvalidInput, "expected an object holding '{}'", key);
  auto it = j.find(key);
  if (it == j.end()) return fail(ErrorCode::kInvalidInput, "missing key '{}'", key);
  return &*it;
}
Result<std::string> get_string(const json& j, const char* key) {
  auto m = member(j, key);
  if (!m) return std::unexpected(m.error());
  if (!(*m)->is_string()) return fail(ErrorCode::kInvalidInput, "'{}' must be a string", key);
  return (*m)->get<std::string>();
}
Result<std::uint64_t> get_u64(const json& j, const char* key) {
  auto m = member(j, key);
  if (!m) return std::unexpected(m.error());
  if (!(*m)->is_number_unsigned()) return fail(ErrorCode::kInvalidInput, "'{}' must be a non-negative integer", key);
  return (*m)->get<std::uint64_t>();
}
Result<std::int64_t> get_i64(const json& j, const char* key) {
  auto m = member(j, key);
  if (!m) return std::unexpected(m.error());
  if (!(*m)->is_number_integer()) return fail(ErrorCode::kInvalidInput, "'{}' must be an integer", key);
  return (*m)->get<std::int64_t>();
}
Result<double> get_double(const json& j, const char* key) {
  auto m = member(j, key);
  if (!m) return std::unexpected(m.error());
  if (!(*m)->is_number()) return fail(ErrorCode::kInvalidInput, "'{}' must be a number", key);
  const double d = (*m)->get<double>();
  if (!std::isfinite(d)) return fail(ErrorCode::kInvalidInput, "'{}' must be finite", key);
  return d;
}
Result<bool> get_bool(const json& j, const char* key) {
  auto m = member(j, key);
  if (!m) return std::unexpected(m.error());
  if (!(*m)->is_boolean()) return fail(ErrorCode::kInvalidInput, "'{}' must be true or false", key);
  return (*m)->get<bool>();
}
Result<std::vector<std::string>> get_strings(const json& j, const char* key) {
  auto m = member(j, key);
  if (!m) return std::unexpected(m.error());
  if (!(*m)->is_array()) return fail(ErrorCode::kInvalidInput, "'{}' must be a list", key);
  std::vector<std::string> out;
  for (const auto& e : **m) {
    if (!e.is_string()) return fail(ErrorCode::kInvalidInput, "'{}' must list strings", key);
    out.push_back(e.get<std::string>());
  }
  return out;
}
Result<Point> to_point(const json& j) {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number()) {
    return fail(ErrorCode::kInvalidInput, "a point is [x, y]");
  }
  Point p{j[0].get<double>(), j[1].get<double>()};
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) return fail(ErrorCode::kInvalidInput, "a point must be finite");
  return p;
}
Result<std::map<CapabilityId, double>> get_levels(const json& j, const char* key) {
  auto m = member(j, key);
  if (!m) return std::unexpected(m.error());
  if (!(*m)->is_object()) return fail(ErrorCode::kInvalidInput, "'{}' must map capabilities to values", key);
  std::map<CapabilityId, double> out;
  for (const auto& [cap, v] : (*m)->items()) {
    if (!v.is_number()) return fail(ErrorCode::kInvalidInput, "'{}.{}' must be a number", key, cap);
    const double d = v.get<double>();
    if (!(d >= 0.0 && d <= 1.0)) return fail(ErrorCode::kInvalidInput, "'{}.{}' = {} is outside [0, 1]", key, cap, d);
    out.emplace(CapabilityId{cap}, d);
  }
  return out;
}
#define CADRE_TRY(var, expr)                              \
  auto var##_r = (expr);                                  \
  if (!var##_r) return std::unexpected(var##_r.error()); \
  auto var = std::move(*var##_r)
}  // namespace

// --- encoding ---------------------------------------------------------------------------------
json encode(const Value& v) {
  return std::visit(Overloaded{
                        [](bool b) { return json{{"bool", b}}; },
                        [](std::int64_t i) { return json{{"int", i}}; },
                        [](double d) { return json{{"real", d}}; },
                        [](const std::string& s) { return json{{"string", s}}; },
                        [](const Point& p) { return json{{"point", json::array({p.x, p.y})}}; },
                        [](const Polygon& poly) {
                          json pts = json::array();
                          for (const auto& p : poly) pts.push_back(json::array({p.x, p.y}));
                          return json{{"polygon", pts}};
                        },
                    },
                    v);
}
json encode(const Params& p) {
  json out = json::object();
  for (const auto& [name, v] : p) out[name] = encode(v);
  return out;
}
json encode(const Agent& a) {
  json types = json::array();
  for (const auto& t : a.types) types.push_back(t.value());
  json levels = json::object();
  for (const auto& [cap, v] : a.possesses) levels[cap.value()] = v;
  return {{"id", a.id.value()}, {"types", types}, {"possesses", levels}};
}
json encode(const Assignment& a) {
  return {{"agent", a.agent.value()}, {"role", a.role.value()}, {"goal", a.goal.value}, {"potential", a.potential}};
}
json encode(const GoalInstance& g) {
  json children = json::array();
  for (GoalId c : g.children) children.push_back(c.value);
  return {{"id", g.id.value},
          {"class", g.cls.value()},
          {"params", encode(g.params)},
          {"parent", g.parent ? json(g.parent->value) : json(nullptr)},
          {"children", children},
          {"state", std::string{to_string(g.state)}}};
}
json encode(const Input& in) {
  return std::visit(
      Overloaded{
          [](const AppEvent& e) {
            return json{{"kind", "event"}, {"event", e.cls.value()}, {"params", encode(e.params)}, {"goal", e.pursued.value}};
          },
          [](const GoalAchieved& g) { return json{{"kind", "achieved"}, {"goal", g.goal.value}}; },
          [](const GoalFailed& g) { return json{{"kind", "failed"}, {"goal", g.goal.value}}; },
          [](const AgentJoined& a) { return json{{"kind", "agent_joined"}, {"agent", encode(a.agent)}}; },
          [](const AgentLost& a) { return json{{"kind", "agent_lost"}, {"agent", a.agent.value()}}; },
          [](const PossessesChanged& p) {
            return json{{"kind", "possesses"}, {"agent", p.agent.value()}, {"capability", p.capability.value()}, {"value", p.value}};
          },
          [](const Decommission& d) { return json{{"kind", "decommission"}, {"agent", d.agent.value()}}; },
          [](const Readmit& r) { return json{{"kind", "readmit"}, {"agent", r.agent.value()}}; },
          [](const PinGoal& p) { return json{{"kind", "pin"}, {"goal", p.goal.value}, {"agent", p.agent.value()}}; },
          [](const UnpinGoal& u) { return json{{"kind", "unpin"}, {"goal", u.goal.value}}; },
          [](const ForbidRole& f) { return json{{"kind", "forbid"}, {"role", f.role.value()}, {"agent", f.agent.value()}}; },
          [](const AllowRole& a) { return json{{"kind", "allow"}, {"role", a.role.value()}, {"agent", a.agent.value()}}; },
          [](const Reorganize& r) { return json{{"kind", "reorganize"}, {"mode", std::string{to_string(r.mode)}}}; },
      },
      in);
}
json encode(const ControlState& s) {
  json goals = json::array(), agents = json::array(), assignments = json::array();
  for (const auto& g : s.goals) goals.push_back(encode(g));
  for (const auto& r : s.agents) {
    json a = encode(r.agent);
    a["live"] = r.live;
    a["decommissioned"] = r.decommissioned;
    agents.push_back(a);
  }
  for (const auto& a : s.assignments) assignments.push_back(encode(a));
  json pwa = json::array();
  for (const auto& [g, p] : s.potential_when_assigned) pwa.push_back(json::array({g.value, p}));
  json goal_pins = json::array();
  for (const auto& [g, a] : s.goal_pins) goal_pins.push_back(json::array({g.value, a.value()}));
  json pins = json::array();
  for (const auto& p : s.pins) {
    pins.push_back({{"class", p.goal_class.value()}, {"match", encode(p.match)}, {"agent", p.agent.value()}});
  }
  json rules = json::array();
  for (const auto& r : s.role_restrictions) {
    json agents_of = json::array(), types_of = json::array();
    for (const auto& a : r.agents) agents_of.push_back(a.value());
    for (const auto& t : r.types) types_of.push_back(t.value());
    rules.push_back({{"role", r.role.value()}, {"only", r.only}, {"agents", agents_of}, {"types", types_of}});
  }
  return {{"goals", goals},       {"next_goal_id", s.next_goal_id.value},
          {"agents", agents},     {"assignments", assignments},
          {"potential_when_assigned", pwa}, {"goal_pins", goal_pins},
          {"pins", pins},         {"role_restrictions", rules}};
}

// --- decoding ---------------------------------------------------------------------------------
Result<Value> decode_value(const json& j) {
  if (!j.is_object() || j.size() != 1) return fail(ErrorCode::kInvalidInput, "a value is an object with one typed key");
  // Not a structured binding over items(): that proxy is a temporary (use after scope).
  const auto it = j.begin();
  const std::string& kind = it.key();
  const json& v = it.value();
  if (kind == "bool" && v.is_boolean()) return Value{v.get<bool>()};
  if (kind == "int" && v.is_number_integer()) return Value{v.get<std::int64_t>()};
  if (kind == "real" && v.is_number()) {
    const double d = v.get<double>();
    if (!std::isfinite(d)) return fail(ErrorCode::kInvalidInput, "a real value must be finite");
    return Value{d};
  }
  if (kind == "string" && v.is_string()) return Value{v.get<std::string>()};
  if (kind == "point") {
    CADRE_TRY(p, to_point(v));
    return Value{p};
  }
  if (kind == "polygon" && v.is_array()) {
    Polygon poly;
    for (const auto& e : v) {
      CADRE_TRY(p, to_point(e));
      poly.push_back(p);
    }
    return Value{poly};
  }
  return fail(ErrorCode::kInvalidInput, "unknown or mistyped value kind '{}'", kind);
}
Result<Params> decode_params(const json& j) {
  if (!j.is_object()) return fail(ErrorCode::kInvalidInput, "parameters must be an object");
  Params out;
  for (const auto& [name, v] : j.items()) {
    auto value = decode_value(v);
    if (!value) return fail(ErrorCode::kInvalidInput, "parameter '{}': {}", name, value.error().message);
    out.emplace(name, std::move(*value));
  }
  return out;
}
Result<Agent> decode_agent(const json& j) {
  CADRE_TRY(id, get_string(j, "id"));
  CADRE_TRY(types, get_strings(j, "types"));
  CADRE_TRY(levels, get_levels(j, "possesses"));
  Agent a;
  a.id = AgentId{id};
  for (auto& t : types) a.types.emplace_back(std::move(t));
  a.possesses = std::move(levels);
  return a;
}
Result<Assignment> decode_assignment(const json& j) {
  CADRE_TRY(agent, get_string(j, "agent"));
  CADRE_TRY(role, get_string(j, "role"));
  CADRE_TRY(goal, get_u64(j, "goal"));
  CADRE_TRY(potential, get_i64(j, "potential"));
  if (potential < 0 || potential > kScoreOne) return fail(ErrorCode::kInvalidInput, "potential {} out of range", potential);
  return Assignment{AgentId{agent}, RoleId{role}, GoalId{goal}, potential};
}
Result<GoalInstance> decode_goal(const json& j) {
  CADRE_TRY(id, get_u64(j, "id"));
  CADRE_TRY(cls, get_string(j, "class"));
  CADRE_TRY(params_j, member(j, "params"));
  CADRE_TRY(params, decode_params(*params_j));
  CADRE_TRY(parent_j, member(j, "parent"));
  CADRE_TRY(children_j, member(j, "children"));
  CADRE_TRY(state_s, get_string(j, "state"));
  GoalInstance g;
  g.id = GoalId{id};
  g.cls = GoalClassId{cls};
  g.params = std::move(params);
  if (!parent_j->is_null()) {
    if (!parent_j->is_number_unsigned()) return fail(ErrorCode::kInvalidInput, "'parent' must be a goal id or null");
    g.parent = GoalId{parent_j->get<std::uint64_t>()};
  }
  if (!children_j->is_array()) return fail(ErrorCode::kInvalidInput, "'children' must be a list");
  for (const auto& c : *children_j) {
    if (!c.is_number_unsigned()) return fail(ErrorCode::kInvalidInput, "'children' must list goal ids");
    g.children.push_back(GoalId{c.get<std::uint64_t>()});
  }
  auto state = goal_state_from_string(state_s);
  if (!state) return fail(ErrorCode::kInvalidInput, "unknown goal state '{}'", state_s);
  g.state = *state;
  return g;
}
Result<Input> decode_input(const json& j) {
  CADRE_TRY(kind, get_string(j, "kind"));
  if (kind == "event") {
    CADRE_TRY(ev, get_string(j, "event"));
    CADRE_TRY(params_j, member(j, "params"));
    CADRE_TRY(params, decode_params(*params_j));
    CADRE_TRY(goal, get_u64(j, "goal"));
    return Input{AppEvent{EventClassId{ev}, std::move(params), GoalId{goal}}};
  }
  if (kind == "achieved" || kind == "failed") {
    CADRE_TRY(goal, get_u64(j, "goal"));
    if (kind == "achieved") return Input{GoalAchieved{GoalId{goal}}};
    return Input{GoalFailed{GoalId{goal}}};
  }
  if (kind == "agent_joined") {
    CADRE_TRY(agent_j, member(j, "agent"));
    CADRE_TRY(agent, decode_agent(*agent_j));
    return Input{AgentJoined{std::move(agent)}};
  }
  if (kind == "possesses") {
    CADRE_TRY(agent, get_string(j, "agent"));
    CADRE_TRY(cap, get_string(j, "capability"));
    CADRE_TRY(value, get_double(j, "value"));
    return Input{PossessesChanged{AgentId{agent}, CapabilityId{cap}, value}};
  }
  if (kind == "pin") {
    CADRE_TRY(goal, get_u64(j, "goal"));
    CADRE_TRY(agent, get_string(j, "agent"));
    return Input{PinGoal{GoalId{goal}, AgentId{agent}}};
  }
  if (kind == "unpin") {
    CADRE_TRY(goal, get_u64(j, "goal"));
    return Input{UnpinGoal{GoalId{goal}}};
  }
  if (kind == "forbid" || kind == "allow") {
    CADRE_TRY(role, get_string(j, "role"));
    CADRE_TRY(agent, get_string(j, "agent"));
    if (kind == "forbid") return Input{ForbidRole{RoleId{role}, AgentId{agent}}};
    return Input{AllowRole{RoleId{role}, AgentId{agent}}};
  }
  if (kind == "reorganize") {
    CADRE_TRY(mode, get_string(j, "mode"));
    if (mode != "partial" && mode != "full") return fail(ErrorCode::kInvalidInput, "mode must be partial or full");
    return Input{Reorganize{mode == "partial" ? ReorgMode::kPartial : ReorgMode::kFull}};
  }
  if (kind == "agent_lost" || kind == "decommission" || kind == "readmit") {
    CADRE_TRY(agent, get_string(j, "agent"));
    if (kind == "agent_lost") return Input{AgentLost{AgentId{agent}}};
    if (kind == "decommission") return Input{Decommission{AgentId{agent}}};
    return Input{Readmit{AgentId{agent}}};
  }
  return fail(ErrorCode::kInvalidInput, "unknown input kind '{}'", kind);
}
Result<ControlState> decode_state(const json& j) {
  ControlState s;
  auto list = [&](const char* key) -> Result<const json*> {
    auto m = member(j, key);
    if (!m) return std::unexpected(m.error());
    if (!(*m)->is_array()) return fail(ErrorCode::kInvalidInput, "'{}' must be a list", key);
    return *m;
  };
  CADRE_TRY(goals, list("goals"));
  for (const auto& g : *goals) {
    CADRE_TRY(goal, decode_goal(g));
    s.goals.push_back(std::move(goal));
  }
  CADRE_TRY(next, get_u64(j, "next_goal_id"));
  s.next_goal_id = GoalId{next};
  CADRE_TRY(agents, list("agents"));
  for (const auto& a : *agents) {
    CADRE_TRY(agent, decode_agent(a));
    CADRE_TRY(live, get_bool(a, "live"));
    CADRE_TRY(decommissioned, get_bool(a, "decommissioned"));
    s.agents.push_back({std::move(agent), live, decommissioned});
  }
  CADRE_TRY(assignments, list("assignments"));
  for (const auto& a : *assignments) {
    CADRE_TRY(as, decode_assignment(a));
    s.assignments.push_back(std::move(as));
  }
  CADRE_TRY(pwa, list("potential_when_assigned"));
  for (const auto& e : *pwa) {
    if (!e.is_array() || e.size() != 2 || !e[0].is_number_unsigned() || !e[1].is_number_integer()) {
      return fail(ErrorCode::kInvalidInput, "'potential_when_assigned' holds [goal, score] pairs");
    }
    s.potential_when_assigned.emplace(GoalId{e[0].get<std::uint64_t>()}, e[1].get<Score>());
  }
  CADRE_TRY(goal_pins, list("goal_pins"));
  for (const auto& e : *goal_pins) {
    if (!e.is_array() || e.size() != 2 || !e[0].is_number_unsigned() || !e[1].is_string()) {
      return fail(ErrorCode::kInvalidInput, "'goal_pins' holds [goal, agent] pairs");
    }
    s.goal_pins.emplace(GoalId{e[0].get<std::uint64_t>()}, AgentId{e[1].get<std::string>()});
  }
  CADRE_TRY(pins, list("pins"));
  for (const auto& p : *pins) {
    CADRE_TRY(cls, get_string(p, "class"));
    CADRE_TRY(match_j, member(p, "match"));
    CADRE_TRY(match, decode_params(*match_j));
    CADRE_TRY(agent, get_string(p, "agent"));
    s.pins.push_back({GoalClassId{cls}, std::move(match), AgentId{agent}, {}});
  }
  CADRE_TRY(rules, list("role_restrictions"));
  for (const auto& r : *rules) {
    CADRE_TRY(role, get_string(r, "role"));
    CADRE_TRY(only, get_bool(r, "only"));
    CADRE_TRY(agents_of, get_strings(r, "agents"));
    CADRE_TRY(types_of, get_strings(r, "types"));
    RoleRestriction rr{RoleId{role}, only, {}, {}, {}};
    for (auto& a : agents_of) rr.agents.emplace_back(std::move(a));
    for (auto& t : types_of) rr.types.emplace_back(std::move(t));
    s.role_restrictions.push_back(std::move(rr));
  }
  return s;
}

}  // namespace cadre::reorg
